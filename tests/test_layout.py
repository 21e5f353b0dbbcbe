"""The house by role (docs/layout.md): its layers kept, old paths as warning aliases, one assembly
of a run, the backend chosen once, the flat state's offsets named once; the tests' own order."""

from __future__ import annotations

import importlib
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_the_import_contracts_are_kept() -> None:
    """The layers and forbidden imports of pyproject.toml's [tool.importlinter] (CI runs the same)."""
    exe = Path(sys.executable).parent / "lint-imports"
    r = subprocess.run([str(exe)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "0 broken" in r.stdout


def test_the_import_graph_has_no_cycle() -> None:
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import import_graph
    finally:
        sys.path.pop(0)
    known = import_graph.modules(ROOT)
    for runtime in (False, True):  # with and without the imports under TYPE_CHECKING
        graph = import_graph.edges(known, runtime)
        assert import_graph.summary(graph)["cycles"] == []
        assert import_graph.summary(import_graph.units(graph, known))["cycles"] == []


@pytest.mark.parametrize("old, new", [("snake_mj.leaderboard", "snake_mj.experiments.leaderboard"),
                                      ("snake_mj.render", "snake_mj.outputs.render"),
                                      ("snake_mj.plant.analytic", "snake_mj.robots.snake.plant.analytic"),
                                      ("snake_mj.gym_env", "snake_mj.envs.gym")])
def test_an_old_path_is_the_new_module_with_a_warning(old: str, new: str) -> None:
    if old == "snake_mj.gym_env":
        pytest.importorskip("gymnasium")
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        mod = importlib.import_module(old)
    assert mod is importlib.import_module(new)


def test_every_moved_path_names_a_module() -> None:
    from snake_mj._moved import MOVED

    for new in MOVED.values():
        if new == "snake_mj.envs.gym" and importlib.util.find_spec("gymnasium") is None:
            continue
        importlib.import_module(new)


def test_the_backend_is_chosen_once_and_only_the_chosen_part_is_built() -> None:
    from snake_mj.backend import DEFAULT_KERNELS, choose

    built: list[str] = []
    make = lambda name: (lambda: built.append(name) or name)  # noqa: E731
    assert choose("numba", make("compiled"), make("reference")) == "compiled"
    assert choose("numpy", make("compiled"), make("reference")) == "reference"
    assert built == ["compiled", "reference"]
    with pytest.raises(ValueError, match="kernels = 'fortran'"):
        choose("fortran", make("compiled"), make("reference"))
    assert DEFAULT_KERNELS == "numba"


def test_no_part_compares_the_backend_name() -> None:
    """The compiled-or-numpy choice is backend.choose's; a step never tests which path is bound."""
    offenders = []
    for f in list((ROOT / "snake_mj").rglob("*.py")) + list((ROOT / "controllers").rglob("*.py")):
        if f.name == "backend.py":
            continue
        text = f.read_text()
        for needle in ('== "numba"', '== "numpy"', "_fused is not None", ".name == \"numba\""):
            if needle in text:
                offenders.append(f"{f.relative_to(ROOT)}: {needle}")
    assert offenders == []


def test_a_run_is_assembled_from_one_spec_lookup(monkeypatch) -> None:
    from snake_mj import build
    from snake_mj.robots import spec as registry
    from snake_mj.scenarios import load

    sc = load("ch2-baseline", ["duration_s=0.05"])
    calls = []
    real = registry.robot_spec
    monkeypatch.setattr(build, "robot_spec", lambda kind: calls.append(kind) or real(kind))
    run = build.assemble(sc, "analytic")
    assert calls == ["planar"]
    assert run.config.duration_s == 0.05 and run.perturbation is None
    assert run.info["engine"] == "analytic" and run.task.robot_kind == "planar"


def test_the_run_command_is_api_run(monkeypatch, tmp_path) -> None:
    """`snake-mj run` parses, calls snake_mj.api.run with its flags, and prints."""
    from snake_mj import api, cli

    seen = {}
    real = api.run

    def spy(*args, **kw):
        seen.update(kw, args=args)
        return real(*args, **kw)

    monkeypatch.setattr(api, "run", spy)
    assert cli.main(["run", "gait", "--engine", "analytic", "--duration", "0.05", "--seed", "3", "--quiet",
                     "--no-rrd", "--set", "controller.kp=2.0", "--out", str(tmp_path / "r")]) == 0
    assert seen["args"] == ("gait", "analytic") and seen["duration_s"] == 0.05 and seen["seed"] == 3
    assert seen["overrides"] == ["controller.kp=2.0"] and seen["gains"] == "book" and seen["rrd"] is False


def test_the_flat_offsets_are_the_state_layout() -> None:
    from snake_mj.analytic import _layout  # noqa: F401 (makes the offsets callable from compiled code)
    from snake_mj.state import BookState, p_dot_index, p_index, state_length, theta_dot_index

    for n in (2, 3, 10):
        s = BookState(np.arange(n) + 1.0, [10.0, 11.0], np.arange(n) + 20.0, [30.0, 31.0])
        x = s.to_vector()
        assert x.shape == (state_length(n),)
        assert x[p_index(n)] == 10.0 and x[theta_dot_index(n)] == 20.0 and x[p_dot_index(n) + 1] == 31.0
        assert np.array_equal(BookState.from_vector(x).to_vector(), x)

    import numba

    @numba.njit
    def head_rate(x):
        n = (x.shape[0] - 4) // 2
        return x[theta_dot_index(n) + n - 1]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert head_rate(BookState.straight(4).to_vector() + np.arange(12.0)) == 9.0


def test_provenance_names_this_checkouts_commit_and_hashes_real_sources() -> None:
    """The provenance of a run from this checkout is its git commit (the packages' parent folder is
    the work tree's top), and the source hash covers the package files: after the house moved the
    provenance module one folder down, it looked one folder too high and recorded the sha256 of no
    file at all (e3b0c442…) instead of the commit."""
    import hashlib
    import shutil
    import subprocess

    from snake_mj.outputs.provenance import _root, source_hash, source_revision

    assert (_root() / "snake_mj" / "outputs" / "provenance.py").is_file() and (_root() / "controllers").is_dir()
    assert source_hash() != hashlib.sha256(b"").hexdigest()
    if shutil.which("git") and (_root() / ".git").exists():
        head = subprocess.run(["git", "-C", str(_root()), "rev-parse", "HEAD"], capture_output=True, text=True).stdout
        assert source_revision()["git_commit"] == head.strip()


def test_the_longest_first_order_names_existing_test_modules() -> None:
    """``tests/conftest.py`` runs its named modules first (the wall time of the test command on 2
    workers): a renamed or removed module there would silently fall back to collection order."""
    from conftest import LONGEST_FIRST

    assert len(set(LONGEST_FIRST)) == len(LONGEST_FIRST)
    assert [name for name in LONGEST_FIRST if not (ROOT / "tests" / name).is_file()] == []
