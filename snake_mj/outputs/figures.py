"""Book-style figures of one run or of several runs overlaid (the only matplotlib import).

Each figure is one quantity against time (or the CM path in the plane), SI units on the axes,
one line per run: the book's "proposed vs existing" plots when several runs are given. A run
longer than :data:`snake_mj.series.PLOT_MAX_SAMPLES` samples is drawn decimated: a time plot by
its min/max envelope (:func:`snake_mj.series.envelope_index`), the paths and the robot kinds' own
figures by a stride (:func:`snake_mj.series.stride_index`); shorter runs are drawn whole.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from snake_mj.robots.spec import scene_style  # noqa: E402
from snake_mj.series import envelope_index, row_norm, stride_index  # noqa: E402

GAIT_FREQUENCY_LIMIT = 2.0  # rad/s, book §2.5.4

_STYLE = {"figure.figsize": (6.4, 3.6), "axes.grid": True, "grid.alpha": 0.3, "font.size": 10,
          "axes.spines.top": False, "axes.spines.right": False, "savefig.dpi": 130,
          # the layout is tight_layout's, once (_save): a user's matplotlibrc asking for an automatic
          # layout engine would lay every figure out again at each draw
          "figure.autolayout": False, "figure.constrained_layout.use": False}


def _save(fig, path: Path, **savefig_kw: Any) -> Path:
    """Lay ``fig`` out (``tight_layout``), write it to ``path`` and close it.

    ``tight_layout`` leaves a placeholder layout engine on the figure, and ``savefig`` draws a figure
    that has an engine twice: once without rendering, for an engine that moves artists at draw time,
    then for real. After ``tight_layout`` nothing moves, so the engine is dropped and the figure is
    drawn once: the same PNG bytes (``tests/test_figures.py``), 134 against 157 ms a figure
    (docs/performance.md). ``set_layout_engine(None)`` leaves no engine only while the rcParams ask
    for none, which :data:`_STYLE` sees to.
    """
    fig.tight_layout()
    fig.set_layout_engine(None)
    fig.savefig(path, **savefig_kw)
    plt.close(fig)
    return path


def _finish(fig, ax, path: Path, xlabel: str, ylabel: str, title: str, legend: bool = True) -> Path:
    """Label, add the legend, save and close one figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if legend:
        ax.legend(fontsize=8)
    return _save(fig, path)


def _time_plot(runs, key: str, ylabel: str, title: str, path: Path, transform=None, logy=False,
               hlines: tuple[tuple[float, str], ...] = ()) -> bool:
    have = [(lab, ts) for lab, ts in runs if key in ts]
    if not have:
        return False
    fig, ax = plt.subplots()
    for lab, ts in have:
        y = ts[key] if transform is None else transform(ts[key])
        idx = envelope_index(y)
        ax.plot(ts["t"][idx], y[idx], lw=1.0, label=lab)
    for y, lab in hlines:
        ax.axhline(y, color="k", ls="--", lw=0.8, label=lab)
    if logy and any(np.any(np.asarray(line.get_ydata()) > 0) for line in ax.get_lines()):
        ax.set_yscale("log")
    _finish(fig, ax, path, "time t [s]", ylabel, title, legend=len(have) > 1 or bool(hlines))
    return True


def _channel_path(runs, meta: dict[str, Any], path: Path) -> None:
    """Channel: distance along the channel (y) horizontally, across (x) vertically, walls drawn."""
    fig, ax = plt.subplots(figsize=(7.2, 3.2))
    width = meta["channel_width_m"]
    for lab, ts in runs:
        p = ts["p"]
        ax.plot(p[:, 1], 1e3 * p[:, 0], lw=1.0, label=f"CM {lab}".strip())
    for x in (0.0, width):
        ax.axhline(1e3 * x, color="0.35", lw=2.5)
    ax.axhline(1e3 * width / 2, color="k", ls="--", lw=0.8, label="channel centre line")
    ax.set_ylim(-5, 1e3 * width + 5)
    _finish(fig, ax, path, "y, along the channel [m]", "x, across [mm]", "Centre-of-mass path in the channel")


def _cm_path(runs, meta: dict[str, Any], path: Path) -> None:
    if meta.get("channel_width_m") is not None:
        _channel_path(runs, meta, path)
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for lab, ts in runs:
        p = ts["p"]
        ax.plot(p[:, 0], p[:, 1], lw=1.2, label=f"CM {lab}".strip())
    p0 = runs[0][1]["p"][0]
    span = max(1e-3, max(float(np.ptp(ts["p"], axis=0).max()) for _, ts in runs))
    heading = meta.get("heading_rad")
    if heading is not None:
        L = 1.2 * span
        ax.plot([p0[0], p0[0] + L * math.cos(heading)], [p0[1], p0[1] + L * math.sin(heading)], "k--", lw=0.8,
                label="reference heading")
    ax.set_aspect("equal", adjustable="datalim")
    _finish(fig, ax, path, "x [m]", "y [m]", "Centre-of-mass path")


def _pendulum_figures(runs, meta: dict[str, Any], out: Path) -> list[Path]:
    """Book Figs. 1.3-1.4: the VHC error, the joint angles and the shoulder torque over time."""
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.2), sharex=True)
    for lab, ts in runs:
        sfx = f" {lab}".rstrip()
        axes[0].plot(ts["t"], ts["vhc_error"], lw=1.0, label=f"e{sfx}")
        axes[1].plot(ts["t"], ts["theta"][:, 0], lw=1.0, label=f"θ1{sfx}")
        axes[1].plot(ts["t"], ts["theta"][:, 1], lw=1.0, label=f"θ2{sfx}")
        if "tau" in ts:
            axes[2].plot(ts["t"], ts["tau"][:, 0], lw=1.0, label=f"τ{sfx}")
    axes[1].axhline(math.pi, color="k", ls=":", lw=0.8, label="θ2 = π (hanging)")
    for ax, yl, title in zip(axes, ("e [rad]", "angle [rad]", "τ [N m]"),
                             (f"VHC error e = θ1 − {meta.get('vhc_amplitude_rad', 0.25):g} sin 2θ2 (Fig. 1.3)",
                              "Joint angles from the upward vertical", "Shoulder torque (Fig. 1.4)"), strict=True):
        ax.set_ylabel(yl)
        ax.set_title(title)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    return [_save(fig, out / "double_pendulum.png")]


def _wmr_figures(runs, meta: dict[str, Any], out: Path) -> list[Path]:
    """Book Figs. 5.2-5.7: the path with its reference, the flat outputs F = (e_x, e_y), the
    global position error, and the inputs (v, ω)."""
    made = []
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    ts0 = runs[0][1]
    ax.plot(ts0["x_ref"], ts0["y_ref"], "k--", lw=1.0, label="reference")
    for lab, ts in runs:
        ax.plot(ts["p"][:, 0], ts["p"][:, 1], lw=1.2, label=f"robot {lab}".strip())
    ax.plot(ts0["p"][0, 0], ts0["p"][0, 1], "o", color="0.3", ms=4, label="start")
    ax.set_aspect("equal", adjustable="datalim")
    made.append(_finish(fig, ax, out / "wmr_path.png", "x [m]", "y [m]",
                        f"Reference and actual path ({meta.get('trajectory', '')}; Figs. 5.2/5.5)"))
    fig, ax = plt.subplots()
    for lab, ts in runs:
        sfx = f" {lab}".rstrip()
        ax.plot(ts["t"], ts["ex"], lw=1.0, label=f"F1 = e_x{sfx}")
        ax.plot(ts["t"], ts["ey"], lw=1.0, label=f"F2 = e_y{sfx}")
    made.append(_finish(fig, ax, out / "flat_outputs.png", "time t [s]", "F [m]", "Flat outputs (Figs. 5.3/5.6)"))
    fig, ax = plt.subplots()
    for lab, ts in runs:
        sfx = f" {lab}".rstrip()
        ax.plot(ts["t"], ts["x_ref"] - ts["p"][:, 0], lw=1.0, label=f"x_r − x{sfx}")
        ax.plot(ts["t"], ts["y_ref"] - ts["p"][:, 1], lw=1.0, label=f"y_r − y{sfx}")
    made.append(_finish(fig, ax, out / "global_error.png", "time t [s]", "error [m]",
                        "Global frame error (Figs. 5.4/5.7)"))
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.0), sharex=True)
    for lab, ts in runs:
        if "tau" in ts:
            axes[0].plot(ts["t"], ts["tau"][:, 0], lw=1.0, label=f"v {lab}".strip())
            axes[1].plot(ts["t"], ts["tau"][:, 1], lw=1.0, label=f"ω {lab}".strip())
    for ax, yl in zip(axes, ("v [m/s]", "ω [rad/s]"), strict=True):
        ax.set_ylabel(yl)
        ax.legend(fontsize=8)
    axes[0].set_title("Inputs applied (after the wheel-speed limit)")
    axes[1].set_xlabel("time t [s]")
    made.append(_save(fig, out / "inputs.png"))
    return made


def _snake_figures(runs, meta: dict[str, Any], out: Path) -> list[Path]:
    """The CM path, and the true ground friction when the runs have it."""
    _cm_path(runs, meta, out / "cm_path.png")
    made = [out / "cm_path.png"]
    if not any("ct" in ts for _, ts in runs):
        return made  # no ground friction (the channel)
    fkeys = ("mu_t", "mu_n", "μ [-]") if "mu_t" in runs[0][1] else ("ct", "cn", "c [N s/m]")
    fig, ax = plt.subplots()
    for lab, ts in runs:
        if fkeys[0] in ts:
            ax.plot(ts["t"], ts[fkeys[0]], lw=1.0, label=f"tangential {lab}".strip())
            ax.plot(ts["t"], ts[fkeys[1]], lw=1.0, label=f"normal {lab}".strip())
    made.append(_finish(fig, ax, out / "friction.png", "time t [s]", fkeys[2],
                        "Ground friction coefficients (true plant)"))
    return made


SCENE_FIGURES = {"snake": _snake_figures, "pendulum": _pendulum_figures, "wheeled": _wmr_figures}
"""Scene style (:attr:`snake_mj.robots.spec.RobotSpec.scene_style`) → the robot's own figures
(paths, the book's figure layouts), beside the signal plots."""

HLINES: dict[str, tuple[tuple[float, str], ...]] = {
    "gait_frequency": ((GAIT_FREQUENCY_LIMIT, "book limit 2 rad/s"),)}
"""Reference lines by figure name."""


def _thinned(runs: list[tuple[str, dict[str, np.ndarray]]]) -> list[tuple[str, dict[str, np.ndarray]]]:
    """The runs with every series of a long run at a stride (the paths and the kinds' figures)."""
    out = []
    for lab, ts in runs:
        idx = stride_index(len(ts["t"])) if "t" in ts else slice(None)
        out.append((lab, ts if isinstance(idx, slice) else {k: np.asarray(v[idx]) for k, v in ts.items()}))
    return out


def write_figures(runs: list[tuple[str, dict[str, np.ndarray]]], out: Path, meta: dict[str, Any],
                  signals: dict[str, dict[str, Any]],
                  scene_runs: list[tuple[str, dict[str, np.ndarray]]] | None = None) -> list[Path]:
    """Write every applicable figure for ``runs`` (label, time series) into ``out``; return paths.

    One time plot per declared signal with ``plot`` set (vectors as their norm), titled by its
    label and unit, and the robot's own figures by its scene style (:data:`SCENE_FIGURES`: the
    snake's CM path and true ground friction; the side examples' book figure layouts), drawn for
    ``scene_runs`` only when given (the runs in ``meta``'s scene: a flat-ground run is not drawn in
    a channel's coordinates).
    """
    out.mkdir(parents=True, exist_ok=True)
    made: list[Path] = []
    norm = lambda a: row_norm(a) if a.ndim == 2 else np.abs(a)  # noqa: E731
    with plt.rc_context(_STYLE):
        made += SCENE_FIGURES[scene_style(meta)](_thinned(runs if scene_runs is None else scene_runs), meta, out)
        for key, s in signals.items():
            if not s.get("plot"):
                continue
            name = s.get("figure") or key
            vector = any(key in ts and ts[key].ndim == 2 for _, ts in runs)
            title = f"{s['label'].split(' [')[0]} ({s['unit']})" if s.get("unit") else s["label"]
            if _time_plot(runs, key, s["label"], title, out / f"{name}.png", norm if vector else None,
                          bool(s.get("logy")), HLINES.get(name, ())):
                made.append(out / f"{name}.png")
    return made


def scaling_figure(rows: list[dict[str, Any]], path: Path) -> Path:
    """Per-control-step cost against n, log-log, one line per (scenario, engine), with the
    (n/10)² bound through the n = 10 point."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots()
        groups: dict[str, list[tuple[int, float]]] = {}
        for r in rows:
            groups.setdefault(f"{r['scenario']} ({r['engine']})", []).append((r["n"], r["per_step_us"]))
        for lab, pts in sorted(groups.items()):
            n, c = np.array(sorted(pts)).T
            line, = ax.loglog(n, c, "o-", lw=1.0, label=lab)
            if 10 in n:
                c10 = c[list(n).index(10)]
                ax.loglog(n, c10 * (n / 10) ** 2, ":", lw=0.8, color=line.get_color())
        ax.plot([], [], "k:", lw=0.8, label="(n/10)² bound")
        return _finish(fig, ax, path, "links n", "cost per control step [µs]", "Scaling with the number of links")


def speed_map_figure(doc: dict[str, Any], path: Path) -> Path:
    """C8's speed map v(ω) (λ̇ held) per engine, the loop's equilibrium line v_ref − ω/k_λ and the
    closed-loop end states from λ̇(0) (``scripts/channel_speed_map.py``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots()
        rows = doc["rows"]
        for e, mark in (("analytic", "o-"), ("mujoco", "s--")):
            pts = sorted((r["omega0_radps"], r["mean_vt_mps"]) for r in rows if r["engine"] == e and r["held"])
            if pts:
                w, v = np.array(pts).T
                ax.plot(w, v, mark, ms=4, lw=1.0, label=f"v(ω), λ̇ held ({e})")
            end = [(r["mean_lam_dot_radps"], r["mean_vt_mps"]) for r in rows if r["engine"] == e and not r["held"]]
            if end:
                lw, lv = np.array(end).T
                ax.plot(lw, lv, "x" if e == "analytic" else "+", ms=9, label=f"closed loop's end state ({e})")
        w = np.linspace(min(r["omega0_radps"] for r in rows), max(r["omega0_radps"] for r in rows), 50)
        ax.plot(w, doc["v_ref_mps"] - w / doc["k_lam"], "k:", lw=1.0, label="equilibria: v = v_ref − ω/k_λ")
        return _finish(fig, ax, path, "gait frequency ω = λ̇ [rad/s]", "mean v_t [m/s]",
                       "C8 in the channel: speed against gait frequency")


def _board_label(controller: str, width: int = 40) -> str:
    """A row's label: a user controller given by file path (``/long/path/mine.py:Mine``) keeps its file
    name, so that a deep path cannot push the panel off the figure; any label is cut at ``width``."""
    path, sep, cls = controller.rpartition(":")
    if sep and ("/" in path or path.endswith(".py")):
        controller = f"{Path(path).name}:{cls}"
    return controller if len(controller) <= width else controller[: width - 1] + "…"


def leaderboard_figure(rows: list[dict[str, Any]], path: Path) -> Path:
    """The IQM of the seeds' scores with its 95 % stratified bootstrap interval per controller, one
    panel per (task, engine), ranked; a tie (interval overlapping the row above) is hatched."""
    path.parent.mkdir(parents=True, exist_ok=True)
    panels = list(dict.fromkeys((r["task"], r["engine"]) for r in rows))
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(len(panels), 1, figsize=(6.4, 1.0 + 0.32 * max(len(rows), 4)), squeeze=False)
        for ax, (task, engine) in zip(axes[:, 0], panels, strict=True):
            rs = [r for r in rows if r["task"] == task and r["engine"] == engine][::-1]
            y = np.arange(len(rs))
            mid = np.array([r["iqm"] for r in rs])
            err = np.array([[r["iqm"] - r["iqm_lo"] for r in rs], [r["iqm_hi"] - r["iqm"] for r in rs]])
            ax.barh(y, mid, xerr=err, color="tab:blue", alpha=0.8, capsize=3,
                    hatch=["//" if r.get("tied_with_above") else "" for r in rs])
            ax.set_yticks(y, [f"{'=' if r.get('tied_with_above') else ''}{r.get('rank', '')} "
                              f"{_board_label(r['controller'])} ({r['success_rate']:.0%})" for r in rs])
            ax.set_xlim(0, 1)
            ax.set_title(f"{task} on {engine}", fontsize=9)
        axes[-1, 0].set_xlabel("score [0, 1]: IQM over seeds, 95 % stratified bootstrap CI\n"
                               "(success rate in brackets; = and hatched: tied with the row above)")
        _save(fig, path, dpi=110)
    return path


def profile_figure(groups: list[dict[str, Any]], path: Path) -> Path:
    """rliable's performance profiles, one panel per (engine, task set): the fraction of a
    controller's (seed, task) runs that score above τ, with its 95 % bootstrap band."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.4), squeeze=False)
        for ax, g in zip(axes[0], groups, strict=True):
            taus = np.asarray(g["taus"])
            for r in g["rows"]:
                c = r["controller"]
                (line,) = ax.plot(taus, g["profile"][c], label=_board_label(c), lw=1.4)
                lo, hi = g["profile_band"][c]
                ax.fill_between(taus, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
            ax.set_xlim(0, 1)
            ax.set_ylim(0, 1.02)
            ax.set_xlabel("score threshold τ")
            ax.set_title(f"{g['engine']}: {', '.join(g['tasks'])}", fontsize=8)
            ax.legend(fontsize=6, loc="upper right")
        axes[0, 0].set_ylabel("fraction of runs with score > τ")
        _save(fig, path, dpi=110)
    return path


def learning_curve_figure(curve: list[dict[str, Any]], reference: dict[str, Any], title: str, path: Path) -> Path:
    """A training's learning curve: the evaluation score (mean over the evaluation seeds, each
    seed a dot) against environment steps, and the book's best law on the same seeds as a line."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        steps = np.array([p["steps"] for p in curve], dtype=float)
        ax.plot(steps, [p["mean_score"] for p in curve], "o-", color="tab:blue", label="policy (mean over seeds)")
        for p in curve:
            ax.scatter([p["steps"]] * len(p.get("scores", [])), p.get("scores", []), s=8, color="tab:blue", alpha=0.4)
        if reference.get("best_score") is not None:
            ax.axhline(reference["best_score"], color="tab:green", ls="--",
                       label=f"book's best: {reference['best']} ({reference['best_score']:.3f})")
        ax.set_xlabel("environment steps (10 ms each)")
        ax.set_ylabel("task score, 60 s runs [0, 1]")
        ax.set_ylim(bottom=0)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
        _save(fig, path, dpi=110)
    return path


def tune_figures(plots: dict[str, Any], out: Path) -> dict[str, dict[str, Any]]:
    """Save the figures of a tuning study: ``{name: function returning matplotlib Axes}`` (Optuna's
    matplotlib visualizations, called here) → ``out/<name>.png``. Returns ``{name: {"file": path or
    None, "note": the plot's warnings, or why it was skipped}}`` (a study too small or too uniform
    for a figure, e.g. importances when every trial scored the same)."""
    import warnings

    made: dict[str, dict[str, Any]] = {}
    out.mkdir(parents=True, exist_ok=True)
    for name, plot in plots.items():
        with plt.rc_context(_STYLE), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                ax = plot()
            except Exception as e:  # Optuna raises for studies it cannot plot (too few trials, one value)
                made[name] = {"file": None, "note": f"skipped: {type(e).__name__}: {e}"}
                plt.close("all")
                continue
            if hasattr(ax, "flat"):  # a grid of Axes, laid out by Optuna
                fig = ax.flat[0].figure
                fig.savefig(out / f"{name}.png")
                plt.close(fig)
            else:
                _save(ax.figure, out / f"{name}.png")
        notes = {str(w.message) for w in caught if w.category.__name__ != "ExperimentalWarning"}  # Optuna's API note
        made[name] = {"file": str(out / f"{name}.png"), "note": "; ".join(sorted(notes))}
    return made


def sweep_figures(rows: list[dict[str, Any]], keys: list[str], metrics: tuple[str, ...], out: Path) -> list[Path]:
    """One figure per swept key: each metric against the key's values (every run a dot, one
    colour per engine), the completed runs only."""
    out.mkdir(parents=True, exist_ok=True)
    made = []
    done = [r for r in rows if r.get("status") == "completed"]
    with plt.rc_context(_STYLE):
        for key in keys:
            vals = [r["params"].get(key) for r in done]
            if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals) or not vals:
                continue
            fig, axes = plt.subplots(len(metrics), 1, figsize=(6.4, 1.9 * len(metrics)), sharex=True, squeeze=False)
            for ax, mk in zip(axes[:, 0], metrics, strict=True):
                for eng in sorted({r["engine"] for r in done}):
                    pts = [(r["params"][key], r["metrics"].get(mk)) for r in done if r["engine"] == eng]
                    pts = [(x, y) for x, y in pts if isinstance(y, (int, float))]
                    if pts:
                        x, y = zip(*pts, strict=True)
                        ax.plot(x, y, "o", ms=4, alpha=0.7, label=eng)
                ax.set_ylabel(mk, fontsize=8)
            axes[0, 0].legend(fontsize=8)
            axes[-1, 0].set_xlabel(key)
            made.append(_save(fig, out / f"{key.replace('.', '_')}.png", dpi=100))
    return made


def crosscheck_figures(name: str, ts_m: dict[str, np.ndarray], ts_a: dict[str, np.ndarray], out: Path,
                       scene: dict[str, Any] | None = None) -> list[Path]:
    """CM paths overlaid, head angle of both engines, joint-angle gap over time (one case); a
    side example gets its own figures with both engines overlaid, in ``out/<name>/``."""
    out.mkdir(parents=True, exist_ok=True)
    runs = [("MuJoCo", ts_m), ("analytic", ts_a)]
    scene = scene or {}
    if SCENE_FIGURES.get(scene_style(scene)) not in (None, _snake_figures):
        (out / name).mkdir(exist_ok=True)
        with plt.rc_context(_STYLE):
            return SCENE_FIGURES[scene_style(scene)](runs, scene, out / name)
    k = min(len(ts_m["t"]), len(ts_a["t"]))
    made = []
    with plt.rc_context(_STYLE):
        meta: dict[str, Any] = {"channel_width_m": scene.get("channel_width_m")}
        _cm_path(runs, meta, out / f"{name}_cm_path.png")
        made.append(out / f"{name}_cm_path.png")
        fig, ax = plt.subplots()
        for lab, ts in runs:
            ax.plot(ts["t"], ts["theta"][:, -1], lw=1.0, label=lab)
        made.append(_finish(fig, ax, out / f"{name}_head_angle.png", "time t [s]", "head angle θ_n [rad]",
                            f"{name}: head angle"))
        gap = -np.diff(ts_m["theta"][:k], axis=1) + np.diff(ts_a["theta"][:k], axis=1)
        fig, ax = plt.subplots()
        ax.plot(ts_m["t"][:k], np.sqrt(np.mean(gap**2, axis=1)), lw=1.0, label="RMS over joints")
        ax.plot(ts_m["t"][:k], np.max(np.abs(gap), axis=1), lw=0.8, alpha=0.7, label="max over joints")
        made.append(_finish(fig, ax, out / f"{name}_joint_gap.png", "time t [s]", "φ_MuJoCo − φ_analytic [rad]",
                            f"{name}: joint-angle gap"))
    return made
