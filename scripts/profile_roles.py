"""Where a run's and a board's wall time goes: a sampling profile (py-spy) summarized by role.

    python scripts/profile_roles.py run ch2-baseline --engine mujoco --duration 60
    python scripts/profile_roles.py board --tasks planar-track-v2 --seeds 2 --duration 60
    python scripts/profile_roles.py run ch2-baseline --engine analytic --duration 60 --json out.json
    python scripts/profile_roles.py tests [PYTEST_ARGS]    the test command's tests (pytest), every process
    python scripts/profile_roles.py tests --raw FILE       summarize a profile recorded before

Runs the command under ``py-spy record`` (``--rate`` samples per second of wall time, the raw
collapsed stacks; a board with ``--jobs 1``, in one process) and sorts every sample into one
role by the frames on its stack, first match wins:

- ``imports``: a module being imported (outside the loop);
- ``numba``: compiling or loading a compiled kernel from the on-disk cache;
- ``build``: assembling plant, controller and task (:func:`snake_mj.build.assemble`);
- ``physics``: MuJoCo's ``mj_step`` (``MujocoPlant._advance_physics``) or the analytic plant's
  compiled RK4 (its ``step``);
- ``plant glue``: the rest of the plant's step and observation (saturation, state read-out, checks);
- ``controller``: the controller's step, with the loop's checks of its output;
- ``block``: the loop's compiled blocks (:mod:`snake_mj.blocks`: physics, law and plant of the
  periods between two logged samples in one native call, which a sampler outside the process
  cannot split);
- ``loop glue``: the rest of the control loop (measurement, perturbation, task, recorder, totals,
  health);
- ``metrics``, ``writing``: the run's metrics, and its files;
- ``board``: the board's own work (statistics, pages, figures);
- ``other``: interpreter start-up and the rest.

``tests`` records the test suite (``python -m pytest -q``: its xdist workers and every process they
start, ``py-spy --subprocesses``) and sorts its samples by :data:`SUITE_ROLES` (:func:`suite_role`),
then by test module: a sample inside a test's own process goes to the module on its stack, one in a
process a test started (a ``snake-mj`` command, a fresh virtual environment, a Ray worker, a spawned
job) to that process's command line, whose stack cannot name the test. Samples are CPU seconds of all
processes together (the suite runs on every core), at ``--rate`` per second and process.

py-spy installs as a wheel (``pip install py-spy``); it samples the process from outside, so the
profile costs the run nothing measurable (the suite's many processes slow it a little).
"""

from __future__ import annotations

import argparse
import collections
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROLES = ("imports", "numba", "build", "physics", "plant glue", "controller", "block", "loop glue", "metrics",
         "writing", "board", "other")


def role(frames: list[str]) -> str:
    """The role of one sample (its frames outermost first; module docstring)."""
    text = ";".join(frames)
    in_loop = "run_loop (snake_mj/runner.py" in text
    if "numba/core/dispatcher.py" in text or "numba/core/caching.py" in text:
        return "numba"
    if "_find_and_load" in text and not in_loop:
        return "imports"
    if "assemble (snake_mj/build.py" in text:
        return "build"
    if in_loop:
        if "_controller_step (snake_mj/runner.py" in text:
            return "controller"
        if re.search(r"Block\.run \(snake_mj/blocks/__init__\.py:\d+\)$", frames[-1]):  # the kernel, native
            return "block"
        if "_advance_physics (snake_mj/plant/mujoco.py" in text:
            return "physics"
        last = frames[-1]
        if re.search(r"Analytic\w*Plant\.(step|_step\w*|_period\w*) ", last):  # the compiled RK4 period, native
            return "physics"
        if re.search(r"Plant\.(step|_step\w*|observe|_observe\w*|saturate) ", text):
            return "plant glue"
        return "loop glue"
    if "compute (snake_mj/outputs/metrics.py" in text:
        return "metrics"
    if "write_run (snake_mj/outputs/runfolder.py" in text:
        return "writing"
    if "snake_mj/experiments/" in text or "snake_mj/outputs/figures.py" in text:
        return "board"
    return "other"


def stacks(raw: Path) -> list[tuple[str, int]]:
    """(collapsed stack, samples) of a py-spy raw profile. A process's name is its command line,
    which may hold newlines (``python -c`` code): a record ends at a line whose last frame closes
    (``... (file.py:12)`` or a process name's quote) before its count; a record left open at the end
    of the file (a truncated profile) is reported on stderr and not counted."""
    out, buf = [], ""
    for line in raw.read_text().splitlines():
        if not buf and not line.strip():
            continue
        buf += line
        head, _, n = buf.rpartition(" ")
        if n.isdigit() and head.endswith((")", '"')):
            out.append((head, int(n)))
            buf = ""
        else:
            buf += "\\n"
    if buf.strip():
        print(f"profile_roles: an unfinished record at the end of {raw} is not counted: {buf[:200]!r}", file=sys.stderr)
    return out


def summarize(raw: Path) -> dict[str, float]:
    """Share of the samples per role (0-1), and the sample count."""
    counts: collections.Counter[str] = collections.Counter()
    for stack, n in stacks(raw):
        counts[role([f.strip() for f in stack.split(";")])] += n
    total = sum(counts.values()) or 1
    return {**{r: counts[r] / total for r in ROLES}, "samples": float(total)}


SUITE_ROLES = (
    ("run figures", ("write_figures (snake_mj/outputs/figures.py",)),
    ("other figures", ("snake_mj/outputs/figures.py", "matplotlib/")),
    ("numba compile", ("numba/core/compiler", "numba/core/typed_passes", "numba/core/dispatcher.py")),
    ("numba (cache, dispatch)", ("numba/",)),
    ("imports", ("_find_and_load",)),
    ("control loop", ("run_loop (snake_mj/runner.py",)),
    ("reference integrators (scipy)", ("scipy/integrate",)),
    ("Ray", ("/ray/",)),
    ("learning (torch, SB3)", ("torch/", "stable_baselines3/")),
    ("docs site (mkdocs)", ("mkdocs",)),
    ("pip (the wheel's install)", ("pip/_internal",)),
    ("hypothesis", ("hypothesis/",)),
)
"""The test suite's roles: first match wins (a figure drawn while a module imports is a figure)."""


def suite_role(stack: str) -> str:
    """The role of one sample of the test suite (:data:`SUITE_ROLES`), ``other`` for the rest."""
    for name, marks in SUITE_ROLES:
        if any(m in stack for m in marks):
            return name
    return "other"


def suite_owner(stack: str) -> str:
    """The test module on the sample's stack, or the command line of the process it ran in."""
    mods = re.findall(r"\((?:tests/)?(test_\w+\.py):\d+\)", stack)
    if mods:
        return mods[0]
    procs = re.findall(r'process \d+:"([^"]*)', stack)
    if not procs:
        return "process: ?"
    cmd = re.sub(r"/tmp/pytest-of-[^/]+/pytest-\d+/popen-gw\d+/", "<tmp>/", procs[-1])  # pytest's tmp_path
    cmd = re.sub(r"\S*/bin/(python|snake-mj)\b", r"\1", cmd)
    cmd = re.sub(r"\S*/site-packages/", "", cmd)
    return "process: " + cmd[:110]


def summarize_tests(raw: Path) -> dict[str, dict[str, int]]:
    """Samples per role and per owner (:func:`suite_owner`), most first; seconds are samples / rate."""
    roles: collections.Counter[str] = collections.Counter()
    owners: collections.Counter[str] = collections.Counter()
    for stack, n in stacks(raw):
        roles[suite_role(stack)] += n
        owners[suite_owner(stack)] += n
    return {"roles": dict(roles.most_common()), "owners": dict(owners.most_common())}


def main() -> int:
    spy = shutil.which("py-spy") or str(Path(sys.executable).parent / "py-spy")
    if sys.argv[1:2] == ["tests"]:  # its own options; every other argument goes to pytest
        tp = argparse.ArgumentParser(prog="profile_roles.py tests", description="the test suite's profile")
        tp.add_argument("--rate", type=int, default=40, help="samples per second and process")
        tp.add_argument("--raw", help="summarize this raw profile instead of recording one")
        tp.add_argument("--top", type=int, default=20, help="the owners listed")
        tp.add_argument("--json", help="also write the samples per role and owner to this file")
        args, pytest_args = tp.parse_known_args(sys.argv[2:])
        return _tests(spy, args, [a for a in pytest_args if a != "--"])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("run", "board"), help="or tests (first): the test suite, its own options")
    ap.add_argument("scenario", nargs="?", default="ch2-baseline")
    ap.add_argument("--engine", default="mujoco")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--tasks", nargs="+", default=["planar-track-v2"])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--rate", type=int, default=200)
    ap.add_argument("--json", help="also write the shares to this file")
    args = ap.parse_args()
    snake = str(Path(sys.executable).parent / "snake-mj")
    with tempfile.TemporaryDirectory() as tmp:
        if args.what == "run":
            cmd = [snake, "run", args.scenario, "--engine", args.engine, "--duration", str(args.duration), "--quiet",
                   "--no-rrd", "--out", f"{tmp}/run"]
        else:
            cmd = [snake, "leaderboard", "--tasks", *args.tasks, "--seeds", str(args.seeds), "--duration",
                   str(args.duration), "--engine", args.engine, "--jobs", "1", "--quiet", "--out", f"{tmp}/board"]
        raw = Path(tmp) / "profile.txt"
        r = subprocess.run([spy, "record", "-r", str(args.rate), "-f", "raw", "-o", str(raw), "--", *cmd],
                           capture_output=True, text=True)
        if r.returncode != 0 or not raw.exists():
            print(r.stderr[-2000:], file=sys.stderr)
            return 1
        shares = summarize(raw)
    print(f"{' '.join(cmd[1:])}: {int(shares['samples'])} samples at {args.rate}/s")
    for k in ROLES:
        print(f"  {k:11s} {100 * shares[k]:5.1f} %")
    if args.json:
        Path(args.json).write_text(json.dumps({"command": cmd[1:], **shares}, indent=2))
    return 0


def _tests(spy: str, args: argparse.Namespace, pytest_args: list[str]) -> int:
    """Record (or read, ``--raw``) the test suite's profile and print its roles and owners."""
    with tempfile.TemporaryDirectory() as tmp:
        raw = Path(args.raw) if args.raw else Path(tmp) / "profile.txt"
        if not args.raw:
            cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *pytest_args]
            r = subprocess.run([spy, "record", "--subprocesses", "-r", str(args.rate), "-f", "raw", "-o", str(raw),
                                "--", *cmd], capture_output=True, text=True)
            if not raw.exists():
                print(r.stderr[-2000:], file=sys.stderr)
                return 1
        doc = summarize_tests(raw)
    total = sum(doc["roles"].values()) or 1
    print(f"the test suite: {total / args.rate:.0f} CPU s sampled at {args.rate}/s per process")
    for k, v in doc["roles"].items():
        print(f"  {k:31s} {v / args.rate:7.1f} s  {100 * v / total:5.1f} %")
    print("by test module, or the process a test started:")
    for k, v in list(doc["owners"].items())[: args.top]:
        print(f"  {v / args.rate:7.1f} s  {k}")
    if args.json:
        Path(args.json).write_text(json.dumps({"rate": args.rate, **doc}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
