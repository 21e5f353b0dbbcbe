"""Show that a change leaves behaviour bit-identical: hash every run of the catalogue.

For every scenario of the catalogue (``snake-mj list``), each engine (analytic, mujoco) and each
kernel backend (``kernels = "numba"`` and ``"numpy"``), run a short simulation and record the
sha256 of every logged array (the arrays ``timeseries.npz`` holds) and of every metric, leaving
out the ones that measure the machine rather than the run (wall time, real-time factor,
per-step controller time, version and provenance). Write them as JSON keyed by
``scenario/engine/kernels``; ``--compare BEFORE.json`` then lists every hash that differs and
exits 1 if any does.

Usage::

    python scripts/identity_check.py --out before.json
    # ... change the code ...
    python scripts/identity_check.py --out after.json --compare before.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

VOLATILE = {"wall_time_s", "real_time_factor", "controller_us_per_step", "version", "provenance"}
"""Metrics that depend on the machine or the checkout, not on the run."""
ENGINES = ("analytic", "mujoco")
KERNELS = ("numba", "numpy")


def _hash_array(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def _hash_value(v: object) -> str:
    return hashlib.sha256(json.dumps(v, sort_keys=True, default=repr).encode()).hexdigest()


def hashes(scenario: str, engine: str, kernels: str, duration_s: float) -> dict[str, object]:
    """The hashes of one short run: ``{"ts": {name: sha}, "metrics": {key: sha}, "status": ...}``."""
    from snake_mj import api
    from snake_mj.outputs import metrics
    from snake_mj.scenarios import load

    sc = load(scenario, [f"duration_s={duration_s!r}", f'kernels="{kernels}"'])
    res = api.simulate(sc, engine)
    m = metrics.compute(res)
    ts = {k: _hash_array(np.asarray(v)) for k, v in sorted(res.timeseries.items())}
    mh = {k: _hash_value(v) for k, v in sorted(m.items()) if k not in VOLATILE}
    return {"status": res.status, "reason": res.reason, "steps": res.steps, "ts": ts, "metrics": mh}


def compare(now: dict, before: dict) -> list[str]:
    """Every difference between two outputs, one line each (empty when identical)."""
    diffs = []
    for key in sorted(set(now) | set(before)):
        a, b = now.get(key), before.get(key)
        if a is None or b is None:
            diffs.append(f"{key}: only in {'before' if a is None else 'now'}")
            continue
        for part in ("status", "reason", "steps"):
            if a[part] != b[part]:
                diffs.append(f"{key} {part}: {b[part]!r} -> {a[part]!r}")
        for part in ("ts", "metrics"):
            for name in sorted(set(a[part]) | set(b[part])):
                if a[part].get(name) != b[part].get(name):
                    diffs.append(f"{key} {part}.{name} differs")
    return diffs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="the JSON of hashes to write")
    ap.add_argument("--compare", type=Path, help="a JSON written before, to compare against")
    ap.add_argument("--duration", type=float, default=1.5, help="simulated seconds per run")
    ap.add_argument("--only", nargs="*", default=None, help="scenario names (default: the whole catalogue)")
    ap.add_argument("--kernels", nargs="*", default=list(KERNELS), choices=KERNELS)
    args = ap.parse_args(argv)
    from snake_mj.scenarios import catalog_names

    names = args.only or catalog_names()
    out: dict[str, object] = {}
    for name in names:
        for engine in ENGINES:
            for kernels in args.kernels:
                t0 = time.perf_counter()
                out[f"{name}/{engine}/{kernels}"] = h = hashes(name, engine, kernels, args.duration)
                print(f"{name}/{engine}/{kernels}: {h['status']} {len(h['ts'])} series "
                      f"({time.perf_counter() - t0:.1f} s)", flush=True)
    args.out.write_text(json.dumps(out, indent=1, sort_keys=True))
    if args.compare is None:
        return 0
    before = json.loads(args.compare.read_text())
    if args.only or set(args.kernels) != set(KERNELS):
        before = {k: v for k, v in before.items() if k in out}
    diffs = compare(out, before)
    print("\n".join(diffs) if diffs else f"identical: {len(out)} runs, every hash equal")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
