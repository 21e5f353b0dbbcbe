"""Which gains a run uses: the book's, the tuned ones shipped with the package, or a file's.

``--gains`` of ``snake-mj run`` and ``snake-mj leaderboard``:

- ``book``: the controller's own defaults and the scenario's ``[controller]`` table (the book's
  tables);
- ``tuned``: the file ``snake_mj/scenarios/tuned/<task>/<controller>-<engine>.toml`` written by
  ``snake-mj tune --write-tuned`` (shipped in the wheel); no file for that task, controller and
  engine is an error naming the path;
- ``hand``: a documented hand-tune, ``snake_mj/scenarios/hand/<task>/<controller>-<engine>.toml``
  (its header names where it is documented); none there is an error naming the path;
- ``both`` (leaderboard only): book and tuned rows side by side, labelled ``[book]`` and
  ``[tuned]``; ``all``: those and a ``[hand]`` row where a hand-tune is documented;
- ``FILE``: a TOML overrides file of the same form.

A gains file holds one ``[controller]`` table: the keys it sets (an unknown key is an error naming
it and the file) and optionally ``kind``, the controller the gains are for (checked). Its values
become ``controller.KEY=VALUE`` overrides after the task's own, so that they win.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.scenarios import catalog_dir, controller_class

CHOICES = ("book", "tuned", "hand", "both", "all")
"""The named ``--gains`` choices (anything else is a file)."""


def tuned_dir() -> Path:
    """Where the shipped tuned gains live (``snake_mj/scenarios/tuned``)."""
    return catalog_dir() / "tuned"


def file_stem(kind: str) -> str:
    """A controller kind as a file name (``module:Class`` and paths flattened)."""
    return kind.replace(":", "_").replace("/", "_")


def tuned_path(task: str, kind: str, engine: str) -> Path:
    """The shipped tuned-gains file of (task, controller, engine)."""
    return tuned_dir() / task / f"{file_stem(kind)}-{engine}.toml"


def hand_path(task: str, kind: str, engine: str) -> Path:
    """The documented hand-tune of (task, controller, engine) (it may not exist)."""
    return catalog_dir() / "hand" / task / f"{file_stem(kind)}-{engine}.toml"


LEARNED = {"ppo": "PPO", "sac": "SAC"}
"""The learned policies a board can enter (``snake-mj train --algo``), by name and row label."""


def policy_path(task: str, algo: str, engine: str) -> Path:
    """The shipped policy of (task, algorithm, the engine it was trained on) (it may not exist):
    ``snake_mj/scenarios/policies/<task>/<algo>-<engine>.npz``."""
    return catalog_dir() / "policies" / task / f"{algo}-{engine}.npz"


def specs(gains: str, task: str, kind: str, engine: str) -> tuple[str, ...]:
    """The choices a board's ``--gains`` makes rows of, for one (task, controller, engine)."""
    if gains == "both":
        return ("book", "tuned")
    if gains == "all":
        return ("book", "tuned") + (("hand",) if hand_path(task, kind, engine).is_file() else ())
    return (gains,)


def _load(path: Path, flag: str) -> dict[str, Any]:
    if not path.is_file():
        raise ScenarioError(flag, f"{path}: no such file")
    try:
        d = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(flag, f"{path}: not a TOML file ({e})") from None
    for k in d:
        if k != "controller" or not isinstance(d[k], dict):
            raise ScenarioError(f"{path}: {k}", "unknown key (a gains file holds one [controller] table)")
    return dict(d.get("controller", {}))


def file_kind(path: str | Path) -> str | None:
    """The controller a gains file names (``[controller] kind``), or None."""
    kind = _load(Path(path), f"--gains {path}").get("kind")
    return str(kind) if kind is not None else None


def read(path: str | Path, kind: str, flag: str = "--gains") -> dict[str, Any]:
    """The values of a gains file for controller ``kind`` (without ``kind``).

    Raises:
        ScenarioError: no such file, not TOML, another table, a ``kind`` that is not ``kind``, or a
            key the controller does not have (the error names the file and the key).
    """
    path = Path(path)
    ctrl = _load(path, f"{flag} {path}")
    named = ctrl.pop("kind", None)
    if named is not None and named != kind:
        raise ScenarioError(f"{path}: controller.kind", f"{named!r}: these gains are not for controller {kind!r}")
    names = {f.name for f in fields(controller_class(kind).Params)}
    for k in ctrl:
        if k not in names:
            raise ScenarioError(f"{path}: controller.{k}",
                                f"unknown key for controller {kind!r} (keys: {sorted(names)})")
    return ctrl


def toml_value(v: Any) -> str:
    """One value as TOML (the gains' types: numbers, strings, booleans, lists of them)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return repr(float(v)) if isinstance(v, float) else repr(int(v))


def overrides(values: dict[str, Any]) -> list[str]:
    """``controller.KEY=VALUE`` overrides of a gains file's values."""
    return [f"controller.{k}={toml_value(v)}" for k, v in values.items()]


def write(path: Path, kind: str, values: dict[str, Any], header: list[str]) -> Path:
    """Write a gains file: ``header`` as comment lines, then ``[controller]`` with ``kind``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"# {h}" for h in header] + ["[controller]", f"kind = {toml_value(kind)}"]
    lines += [f"{k} = {toml_value(v)}" for k, v in values.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def choice(spec: str, task: str | None, kind: str, engine: str) -> tuple[str, list[str]]:
    """(label tag, overrides) of one ``--gains`` choice for (task, controller, engine).

    ``book`` gives ``("", [])``; ``tuned`` the shipped file's values (``"tuned"``; ``task`` must be
    given); a path its file's values (tagged with the file's stem).

    Raises:
        ScenarioError: no tuned file there, or a bad gains file.
    """
    if spec == "book":
        return "", []
    if spec == "tuned":
        if task is None:
            raise ScenarioError("--gains tuned", "the tuned gains are per task: name it with --task")
        path = tuned_path(task, kind, engine)
        if not path.is_file():
            raise ScenarioError("--gains tuned", f"no tuned gains for {kind!r} on {task} ({engine}): {path} does not "
                                "exist (snake-mj tune ... --write-tuned makes it)")
        return "tuned", overrides(read(path, kind, "--gains tuned"))
    if spec == "hand":
        if task is None:
            raise ScenarioError("--gains hand", "the hand-tunes are per task: name it with --task")
        path = hand_path(task, kind, engine)
        if not path.is_file():
            raise ScenarioError("--gains hand", f"no hand-tune documented for {kind!r} on {task} ({engine}): {path}")
        return "hand", overrides(read(path, kind, "--gains hand"))
    if spec in ("both", "all"):
        raise ScenarioError(f"--gains {spec}", "only the leaderboard puts book and tuned rows side by side")
    return Path(spec).stem, overrides(read(spec, kind))


__all__ = ["CHOICES", "LEARNED", "choice", "file_kind", "file_stem", "hand_path", "overrides", "policy_path", "read",
           "specs", "toml_value", "tuned_dir", "tuned_path", "write"]
