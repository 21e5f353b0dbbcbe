"""Which tests compile numba kernels, and for how long: the test command's tests with numba's compile
events recorded in every pytest worker, summed by test.

After ``scripts/setup.sh`` (whose ``snake-mj compile`` fills the cache with the argument types of
the catalogue's runs), a test that still compiles calls a kernel with argument types of its own
(writable arrays where a run hands read-only ones, a test-only function) or a kernel the warm-up
does not reach. Each compile is timed from numba's ``numba:compile`` start to its end; nested
compiles (a kernel's callees) count in their caller's time, so the total is the workers' compile
time. Processes a test starts (``snake-mj`` commands, Ray's workers, the wheel's environment) are
not recorded: ``scripts/profile_roles.py tests`` samples those.

Usage::

    .venv/bin/python scripts/suite_compiles.py [--top 25] [-- PYTEST ARGS]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

PLUGIN = '''
import json, os, time
from numba.core import event

_starts = []
_path = os.path.join(os.environ["SUITE_COMPILES_DIR"], f"{os.getpid()}.jsonl")


class _Timer(event.Listener):
    def on_start(self, ev):
        _starts.append(time.perf_counter())

    def on_end(self, ev):
        seconds = time.perf_counter() - _starts.pop()
        fn = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
        with open(_path, "a") as out:  # a compile is seconds: a file opened per record costs nothing
            out.write(json.dumps({"test": os.environ.get("PYTEST_CURRENT_TEST", "").rsplit(" (", 1)[0],
                                  "kernel": getattr(fn, "__qualname__", "?"), "depth": len(_starts),
                                  "seconds": seconds}) + "\\n")


event.register("numba:compile", _Timer())
'''


def summarize(folder: Path, top: int) -> str:
    """The table of the compiles recorded in ``folder``: total, then the tests by compile time."""
    rows = [json.loads(line) for f in sorted(folder.glob("*.jsonl")) for line in f.read_text().splitlines()]
    outer = [r for r in rows if r["depth"] == 0]
    by_test: dict[str, float] = collections.defaultdict(float)
    kernels: dict[str, list[str]] = collections.defaultdict(list)
    for r in outer:
        by_test[r["test"]] += r["seconds"]
        kernels[r["test"]].append(f"{r['kernel']} {r['seconds']:.1f} s")
    lines = [f"{len(outer)} compiles in the pytest workers, {sum(by_test.values()):.1f} s", "",
             "| compile s | test | kernels |", "|---|---|---|"]
    for test, s in sorted(by_test.items(), key=lambda kv: -kv[1])[:top]:
        lines.append(f"| {s:.1f} | `{test or '(collection)'}` | {', '.join(kernels[test])} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--top", type=int, default=25, help="tests listed (default 25)")
    ap.add_argument("pytest_args", nargs="*", help="after --: passed to pytest")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="suite-compiles-") as tmp:
        plugin_dir, out = Path(tmp, "plugin"), Path(tmp, "events")
        plugin_dir.mkdir()
        out.mkdir()
        (plugin_dir / "suite_compiles_plugin.py").write_text(PLUGIN)
        env = {**os.environ, "SUITE_COMPILES_DIR": str(out),
               "PYTHONPATH": os.pathsep.join(filter(None, [str(plugin_dir), os.environ.get("PYTHONPATH")]))}
        rc = subprocess.run([sys.executable, "-m", "pytest", "-p", "suite_compiles_plugin", *args.pytest_args],
                            env=env).returncode
        print(summarize(out, args.top))
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
