"""Rerun recording of a run (the only rerun import).

Entities (timeline ``sim_time``, a duration in seconds):

| entity | content |
|---|---|
| ``world/ground`` or ``world/walls`` | the floor (planar) or the two channel walls (static) |
| ``world/snake/link_<i>`` | link i as a capsule (planar) or ellipsoid (channel) with a Transform3D over time |
| ``world/cm``, ``world/head`` | current CM and head-link CM points over time |
| ``world/cm_path``, ``world/head_path`` | the whole CM and head paths (static) |
| ``world/reference`` | the reference heading line (static; the WMR: its reference path) |
| ``world/pendulum/link_<i>`` | the double pendulum's rods with their tip masses, over time |
| ``world/robot``, ``world/path`` | the WMR's body over time and its path (static) |
| ``plots/<signal>`` | scalar time series (``send_columns``) |

The default blueprint opens on the 3-D scene beside the head-angle, velocity, VHC and torque plots.
A run longer than :data:`snake_mj.series.PLOT_MAX_SAMPLES` samples is recorded decimated (its
full series stay in ``timeseries.npz``): the scene from every k-th sample
(:func:`snake_mj.series.stride_index`), each plot by its min/max envelope
(:func:`snake_mj.series.envelope_index`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from snake_mj.robots.spec import scene_style
from snake_mj.series import envelope_index, row_norm, stride_index

POSE_DT_S = 0.05
"""Sampling period of the link poses in the recording (s)."""



def _quat_z(theta: np.ndarray) -> np.ndarray:
    """xyzw quaternions of rotations by θ about z."""
    h = 0.5 * theta
    return np.stack([np.zeros_like(h), np.zeros_like(h), np.sin(h), np.cos(h)], axis=-1)


def blueprint(plots: list[tuple[str, str]]) -> rrb.Blueprint:
    """The default layout: scene on the left, the declared plotted signals on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/world", name="snake"),
            rrb.Vertical(*[rrb.TimeSeriesView(origin=f"/plots/{name}", name=label) for name, label in plots[:6]]),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _pose_index(t: np.ndarray) -> np.ndarray:
    """Samples every :data:`POSE_DT_S`."""
    stride = max(1, int(round(POSE_DT_S / max(float(t[1] - t[0]), 1e-12)))) if len(t) > 1 else 1
    return np.arange(0, len(t), stride)


def _snake_world(rec: rr.RecordingStream, ts: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    """The snake: links, floor or walls, CM and head paths, the reference heading."""
    t = ts["t"]
    theta, p = ts["theta"], ts["p"]
    n = theta.shape[1]
    l = meta["half_length_m"]
    channel = "channel_width_m" in meta  # the channel snake's scene gives its walls
    # link CM positions from the chain kinematics (book eq. 1.3), all samples at once: (T, n)
    from snake_mj.analytic.chain import ChainModel
    from snake_mj.params import RobotParams

    X, Y = (a.T for a in ChainModel(RobotParams(n=n, half_length=l)).link_positions(theta.T, p.T))
    z = meta.get("radius_m", 0.02) if not channel else 0.0
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    span = float(max(np.ptp(p[:, 0]), np.ptp(p[:, 1]), 4 * n * l))
    cx, cy = float(p[:, 0].mean()), float(p[:, 1].mean())
    if channel:
        d = meta["channel_width_m"]
        ylo, yhi = float(Y.min()) - 1.0, float(Y.max()) + 1.0
        rec.log("world/walls", rr.Boxes3D(centers=[[-0.005, (ylo + yhi) / 2, 0.0], [d + 0.005, (ylo + yhi) / 2, 0.0]],
                                          half_sizes=[[0.005, (yhi - ylo) / 2, 0.03]] * 2,
                                          colors=[[140, 150, 165, 160]] * 2, fill_mode="solid"), static=True)
    else:
        rec.log("world/ground", rr.Boxes3D(centers=[[cx, cy, -0.001]], half_sizes=[[span, span, 0.001]],
                                           colors=[[40, 60, 80, 255]], fill_mode="solid"), static=True)
    heading = meta.get("heading_rad")
    if heading is not None:
        L = 1.2 * span
        rec.log("world/reference", rr.LineStrips3D([[[p[0, 0], p[0, 1], z], [p[0, 0] + L * math.cos(heading),
                                                    p[0, 1] + L * math.sin(heading), z]]],
                                                   colors=[[40, 220, 80]], radii=0.004), static=True)
    rec.log("world/cm_path", rr.LineStrips3D([np.column_stack([p, np.full(len(p), z)])], colors=[[255, 200, 0]],
                                             radii=0.003), static=True)
    rec.log("world/head_path", rr.LineStrips3D([np.column_stack([X[:, -1], Y[:, -1], np.full(len(p), z)])],
                                               colors=[[230, 80, 60]], radii=0.002), static=True)
    idx = _pose_index(t)
    tp = t[idx]
    # each link is an entity with a static shape in its own frame (CM origin, x along the link)
    # and a Transform3D over time (translation = link CM, rotation = θ about z)
    quats = _quat_z(theta[idx])
    times = [rr.TimeColumn("sim_time", duration=tp)]
    q_y = [0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)]  # capsule z axis → link x axis
    r = meta.get("radius_m", 0.02)
    for i in range(n):
        color = [220, 60, 50] if i == n - 1 else [220, 140, 50]
        entity = f"world/snake/link_{i + 1}"
        if channel:
            shape = rr.Ellipsoids3D(half_sizes=[[l, meta["a_m"], meta["a_m"]]], colors=[color], fill_mode="solid")
        else:
            shape = rr.Capsules3D(lengths=[2 * (l - r)], radii=[r], translations=[[-(l - r), 0.0, 0.0]],
                                  quaternions=[q_y], colors=[color])
        rec.log(entity, shape, static=True)
        pos = np.column_stack([X[idx, i], Y[idx, i], np.full(len(idx), z)])
        rec.send_columns(entity, indexes=times, columns=rr.Transform3D.columns(translation=pos, quaternion=quats[:, i]))
    rec.send_columns("world/cm", indexes=[rr.TimeColumn("sim_time", duration=tp)],
                     columns=rr.Points3D.columns(positions=np.column_stack([p[idx], np.full(len(idx), z + 0.01)])))
    rec.send_columns("world/head", indexes=[rr.TimeColumn("sim_time", duration=tp)],
                     columns=rr.Points3D.columns(positions=np.column_stack([X[idx, -1], Y[idx, -1],
                                                                           np.full(len(idx), z + 0.01)])))


def _quat_y(theta: np.ndarray) -> np.ndarray:
    """xyzw quaternions of rotations by θ about y."""
    h = 0.5 * theta
    return np.stack([np.zeros_like(h), np.sin(h), np.zeros_like(h), np.cos(h)], axis=-1)


def _pendulum_world(rec: rr.RecordingStream, ts: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    """The double pendulum in the x-z plane: two rods with their tip masses, the tip path."""
    t, th = ts["t"], ts["theta"]
    l = meta["link_length_m"]
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    x1, z1 = l * np.sin(th[:, 0]), l * np.cos(th[:, 0])
    x2, z2 = x1 + l * np.sin(th[:, 1]), z1 + l * np.cos(th[:, 1])
    rec.log("world/tip_path", rr.LineStrips3D([np.column_stack([x2, np.zeros_like(x2), z2])], colors=[[255, 200, 0]],
                                              radii=0.005), static=True)
    idx = _pose_index(t)
    times = [rr.TimeColumn("sim_time", duration=t[idx])]
    origins = (np.zeros((len(idx), 3)), np.column_stack([x1[idx], np.zeros(len(idx)), z1[idx]]))
    for i in range(2):
        entity = f"world/pendulum/link_{i + 1}"
        rec.log(entity, rr.Capsules3D(lengths=[l], radii=[0.02 * l], colors=[[220, 140, 50]]), static=True)
        rec.log(f"{entity}/mass", rr.Points3D([[0.0, 0.0, l]], radii=[0.07 * l], colors=[[220, 60, 50]]), static=True)
        rec.send_columns(entity, indexes=times,
                         columns=rr.Transform3D.columns(translation=origins[i], quaternion=_quat_y(th[idx, i])))


def _wmr_world(rec: rr.RecordingStream, ts: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    """The wheeled robot on the floor: its body over time, its path and the reference path."""
    t, p, th = ts["t"], ts["p"], ts["theta"][:, 0]
    r, B = meta["wheel_radius_m"], meta["track_m"]
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    lo, hi = p.min(axis=0) - 0.5, p.max(axis=0) + 0.5
    rec.log("world/ground", rr.Boxes3D(centers=[[*(lo + hi) / 2, -0.001]], half_sizes=[[*(hi - lo) / 2, 0.001]],
                                       colors=[[40, 60, 80, 255]], fill_mode="solid"), static=True)
    if "x_ref" in ts:
        ref = np.column_stack([ts["x_ref"], ts["y_ref"], np.full(len(t), 0.002)])
        rec.log("world/reference", rr.LineStrips3D([ref[np.all(np.isfinite(ref), axis=1)]], colors=[[40, 220, 80]],
                                                   radii=0.004), static=True)
    rec.log("world/path", rr.LineStrips3D([np.column_stack([p, np.full(len(p), 0.003)])], colors=[[255, 200, 0]],
                                          radii=0.003), static=True)
    idx = _pose_index(t)
    from snake_mj.robots.wmr.model import CHASSIS_HALF_M

    rec.log("world/robot", rr.Boxes3D(half_sizes=[list(CHASSIS_HALF_M)], colors=[[60, 110, 200]], fill_mode="solid"),
            static=True)
    rec.log("world/robot/wheels", rr.Boxes3D(centers=[[0, -B / 2, 0], [0, B / 2, 0]], half_sizes=[[r, 0.005, r]] * 2,
                                             colors=[[30, 30, 30]] * 2, fill_mode="solid"), static=True)
    rec.send_columns("world/robot", indexes=[rr.TimeColumn("sim_time", duration=t[idx])],
                     columns=rr.Transform3D.columns(translation=np.column_stack([p[idx], np.full(len(idx), r)]),
                                                    quaternion=_quat_z(th[idx])))


WORLDS = {"snake": _snake_world, "pendulum": _pendulum_world, "wheeled": _wmr_world}
"""Scene style (:attr:`snake_mj.robots.spec.RobotSpec.scene_style`) → the writer of its 3-D scene."""


def write_rrd(path: Path, ts: dict[str, np.ndarray], meta: dict[str, Any], recording_id: str,
              frames: tuple[np.ndarray, np.ndarray] | None = None,
              signals: dict[str, dict[str, Any]] | None = None) -> Path:
    """Write the recording of one run to ``path``.

    Args:
        ts: the run's time series (see :mod:`snake_mj.runner`).
        meta: the scene (:func:`snake_mj.build.scene`): ``style`` (a key of :data:`WORLDS`; a
            scene written without one: its ``kind``'s) and what its world writer needs (the snake:
            ``half_length_m``, ``radius_m`` or ``a_m``, ``channel_width_m``, ``heading_rad``),
            ``scenario``, ``engine``.
        recording_id: a stable id (the same seed and scenario give the same id).
        frames: optional (times, RGB frames) rendered off-screen, logged as images.
        signals: the run's signal declarations: every scalar signal is logged under
            ``plots/<name>``, a plotted vector as its norm under ``plots/<figure>``.
    """
    rec = rr.RecordingStream("snake_mj", recording_id=recording_id, send_properties=False)
    rec.send_recording_name(f"{meta.get('scenario', '')} ({meta.get('engine', '')})")
    t = ts["t"]
    idx = stride_index(len(t))
    world = WORLDS[scene_style(meta)]
    world(rec, ts if isinstance(idx, slice) else {k: np.asarray(v[idx]) for k, v in ts.items()}, meta)
    plots: list[tuple[str, str]] = []
    for key, sdecl in (signals or {}).items():
        y = ts.get(key)
        if y is None or key == "t" or (y.ndim == 2 and not sdecl.get("plot")) or y.ndim > 2:
            continue
        name = key if y.ndim == 1 else (sdecl.get("figure") or key)
        if y.ndim == 2:
            y = row_norm(y)
        keep = envelope_index(y)
        ty, y = t[keep], y[keep]
        ok = np.isfinite(y)
        if not ok.any():
            continue
        rec.send_columns(f"plots/{name}", indexes=[rr.TimeColumn("sim_time", duration=ty[ok])],
                         columns=rr.Scalars.columns(scalars=y[ok]))
        if sdecl.get("plot"):
            plots.append((name, sdecl.get("label", name)))
    if frames is not None:
        ft, imgs = frames
        for ti, img in zip(ft, imgs, strict=True):
            rec.set_time("sim_time", duration=float(ti))
            rec.log("camera/image", rr.Image(img).compress(jpeg_quality=85))
    rec.save(path, default_blueprint=blueprint(plots))
    return path


def read_entities(path: Path) -> set[str]:
    """Entity paths stored in an ``.rrd`` (for checks), read with ``rerun.chunk.RrdReader``."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    out: set[str] = set()
    for chunk in reader.stream():
        out.add(str(chunk.entity_path))
    return out
