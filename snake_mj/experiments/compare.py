"""``snake-mj compare``: overlay two or more run folders (the book's "proposed vs existing" plots)."""

from __future__ import annotations

import json
from pathlib import Path

from snake_mj.outputs.metrics import MAIN_KEYS
from snake_mj.outputs.runfolder import read_run


def _fmt(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def compare(run_dirs: list[Path], out: Path, labels: list[str] | None = None) -> Path:
    """Overlay run folders: write ``figures/`` (overlaid), ``compare.md`` and ``compare.json`` into ``out``.

    Args:
        run_dirs: two or more run folders (``snake-mj run``, ``snake_mj.run``).
        out: output folder (created).
        labels: the runs' names in legends and tables (default: "scenario (engine)").

    Returns:
        The path of ``compare.md`` (the metrics table; ``compare.json`` holds the same rows).

    Raises:
        ScenarioError: a folder that is not a run folder.
    """
    from snake_mj.outputs import figures

    runs, table = [], []
    given, labels = labels, []
    folders = [read_run(d) for d in run_dirs]
    # the runs' own main metrics (the snake's MAIN_KEYS; a side example's task declares its own)
    keys = tuple(dict.fromkeys(k for f in folders for k in f.metrics.get("main_metrics") or MAIN_KEYS))
    for i, (d, f) in enumerate(zip(run_dirs, folders, strict=True)):
        m, ts = f.metrics, f.timeseries
        label = given[i] if given else f"{m['scenario']} ({m['engine']})"
        if label in labels:
            label = f"{label} [{d.name}]"
        labels.append(label)
        runs.append((label, ts))
        table.append({"run": str(d), "label": label, **{k: m.get(k) for k in ("status",) + keys}})
    meta = folders[0].scene
    signals: dict = {}
    for f in folders:
        signals.update(f.signals)
    out.mkdir(parents=True, exist_ok=True)
    # the scene's own figures (the CM path in the channel) only for the runs in the first run's scene
    same = [r for r, f in zip(runs, folders, strict=True) if f.scene.get("kind") == meta.get("kind")]
    figures.write_figures(runs, out / "figures", meta, signals, scene_runs=same)
    (out / "compare.json").write_text(json.dumps(table, indent=2))
    cols = ["label", "status", *keys]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in table:
        lines.append("| " + " | ".join(_fmt(row[c]) for c in cols) + " |")
    (out / "compare.md").write_text("\n".join(lines) + "\n")
    return out / "compare.md"
