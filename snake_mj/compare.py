"""``snake-mj compare``: overlay two or more run folders (the book's "proposed vs existing" plots)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from snake_mj.errors import ScenarioError
from snake_mj.metrics import MAIN_KEYS


def load_run(run_dir: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(metrics, time series) of a run folder."""
    mpath, tpath = run_dir / "metrics.json", run_dir / "timeseries.npz"
    if not mpath.exists() or not tpath.exists():
        raise ScenarioError(str(run_dir), "not a run folder (metrics.json and timeseries.npz expected)")
    with np.load(tpath) as z:
        ts = {k: z[k] for k in z.files}
    return json.loads(mpath.read_text()), ts


def _fmt(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def compare(run_dirs: list[Path], out: Path) -> Path:
    """Write ``figures/`` (overlaid), ``compare.md`` and ``compare.json`` into ``out``."""
    from snake_mj import figures
    from snake_mj.api import figure_meta
    from snake_mj.scenarios import Scenario

    import tomllib

    runs, table = [], []
    labels = []
    for d in run_dirs:
        m, ts = load_run(d)
        label = f"{m['scenario']} ({m['engine']})"
        if label in labels:
            label = f"{label} [{d.name}]"
        labels.append(label)
        runs.append((label, ts))
        table.append({"run": str(d), "label": label, **{k: m.get(k) for k in ("status",) + MAIN_KEYS}})
    first = json.loads((run_dirs[0] / "metrics.json").read_text())
    meta = figure_meta(Scenario(tomllib.loads(first["scenario_file"]), str(run_dirs[0])))
    out.mkdir(parents=True, exist_ok=True)
    figures.write_figures(runs, out / "figures", meta)
    (out / "compare.json").write_text(json.dumps(table, indent=2))
    cols = ["label", "status", *MAIN_KEYS]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in table:
        lines.append("| " + " | ".join(_fmt(row[c]) for c in cols) + " |")
    (out / "compare.md").write_text("\n".join(lines) + "\n")
    return out / "compare.md"
