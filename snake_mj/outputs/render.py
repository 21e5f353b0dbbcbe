"""Off-screen rendering through EGL: MP4 videos and frames of runs (issue 6).

Both engines render alike: the MJCF model of the scenario is posed kinematically from the
logged book state at each frame (``mj_forward``, no physics step), so an analytic run looks like
a MuJoCo run. A second run can be overlaid as a translucent ghost (a compare video). The camera
``track`` follows the snake's CM from above (planar) or along the channel (channel); the reference
heading is drawn as a green line and the time as a caption. Encoding: H.264 through
imageio-ffmpeg.

MuJoCo's backend is chosen before MuJoCo is first imported (:mod:`snake_mj._gl`): ``egl``
unless the user set ``MUJOCO_GL``. Without EGL this module raises :class:`RenderUnavailable`
naming the Debian packages that provide it.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from snake_mj._gl import EGL_PACKAGES, egl_library_available
from snake_mj.errors import RenderUnavailable
from snake_mj.scenario import Scenario
from snake_mj.state import BookState

RRD_FRAME_RATE = 2.0
"""Frames per simulated second also logged into the run's .rrd."""
MAX_AUTO_VIDEO_S = 60.0
"""With ``speed=None`` a run plays back in real time unless it would last longer than this."""


MAX_FPS = 240.0
"""Highest frame rate of a video (frames per second of playback)."""


def check_size(size: tuple[int, int]) -> None:
    """``--size``: even width and height, 16-1920 by 16-1080 (ValueError naming the flag)."""
    w, h = size
    if w % 2 or h % 2 or w < 16 or h < 16 or w > 1920 or h > 1080:
        raise ValueError(f"--size {w}x{h}: width and height must be even, 16-1920 by 16-1080")


def check_options(fps: float, speed: float | None, size: tuple[int, int] = (640, 480)) -> None:
    """``--fps`` in (0, :data:`MAX_FPS`], ``--speed`` (None: automatic) a positive finite number
    and ``--size`` (:func:`check_size`); ValueError naming the flag otherwise."""
    check_size(size)
    if not (0 < fps <= MAX_FPS):
        raise ValueError(f"--fps {fps!r}: must lie in (0, {MAX_FPS:g}] frames per second")
    if speed is not None and not (0 < speed < math.inf):
        raise ValueError(f"--speed {speed!r}: must be a positive finite speed-up")


def auto_speed(duration_s: float) -> float:
    """Playback speed-up so that a video lasts at most ``MAX_AUTO_VIDEO_S`` (≥ 1: real time)."""
    return max(1.0, duration_s / MAX_AUTO_VIDEO_S)


def check_backend() -> str:
    """The GL backend, or :class:`RenderUnavailable` with the packages that provide EGL."""
    backend = os.environ.get("MUJOCO_GL", "")
    if backend in ("disable", "disabled", "off", "false", "0"):
        raise RenderUnavailable(f"off-screen rendering needs EGL, which is not available here "
                                f"(MUJOCO_GL={backend!r}); install {EGL_PACKAGES}")
    if backend == "egl" and not egl_library_available():
        raise RenderUnavailable(f"MUJOCO_GL=egl but no libEGL could be loaded; install {EGL_PACKAGES}")
    return backend


@dataclass
class VideoResult:
    """A rendered video and what it cost."""

    path: Path
    frames: int
    size: tuple[int, int]
    fps: float
    fps_rendered: float
    rrd_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rrd_frames: list[np.ndarray] = field(default_factory=list)


def _ghostify(root) -> None:
    """Make every visible geom of a model translucent blue-grey."""
    for mat in root.asset.get_children("material"):
        mat.rgba = [0.45, 0.6, 0.95, 0.35]
    for cam in root.find_all("camera"):
        cam.remove()
    for site in root.find_all("site"):
        site.remove()
    for geom in root.find_all("geom"):
        if geom.name in ("floor", "wall_left", "wall_right"):
            geom.remove()


class SceneRenderer:
    """Pose-and-render for one scenario (and optionally a ghost of a second run).

    Args:
        sc: the run's scenario (its video model and scene).
        size: (width, height) in pixels.
        camera: the model's camera.
        ghost: also pose a translucent second model.
        origin: the run's initial CM (m), where the planar reference line starts (its logged
            ``p[0]``); None: the world origin.
    """

    def __init__(self, sc: Scenario, size: tuple[int, int] = (640, 480), camera: str = "track",
                 ghost: bool = False, origin: np.ndarray | None = None) -> None:
        check_backend()
        import mujoco

        from snake_mj import build
        from snake_mj.mjcf import to_xml

        self.sc = sc
        poser, make = build.render_models(sc)
        self.kind = sc.robot_kind
        self.heading_ref = float(build.scene(sc).get("heading_rad", 0.0))
        # where the reference line starts: the run's logged initial CM (none logged: the origin)
        self.p0 = np.zeros(2) if origin is None else np.asarray(origin, dtype=float)
        root = make()
        self._place_reference(root)
        if ghost:
            g = make()
            g.model = "ghost"
            _ghostify(g)
            for pair in g.contact.get_children("pair"):
                pair.remove()
            for tag in ("motor", "velocity"):
                for act in g.actuator.get_children(tag):
                    act.remove()
            root.worldbody.attach(g)
        self.model = mujoco.MjModel.from_xml_string(to_xml(root))
        self.data = mujoco.MjData(self.model)
        self.posers = [poser(self.model)]
        if ghost:
            self.posers.append(poser(self.model, "ghost/"))
        names = [mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(self.model.ncam)]
        if camera not in names:
            raise RenderUnavailable(f"camera {camera!r} not in the model (cameras: {names})")
        self.camera = camera
        check_size(size)
        w, h = size
        try:
            self.renderer = mujoco.Renderer(self.model, height=h, width=w)
        except Exception as e:  # no usable GL context
            raise RenderUnavailable(
                f"could not create an off-screen GL context ({e}); install {EGL_PACKAGES}"
            ) from None

    def _place_reference(self, root) -> None:
        """Put the green reference line along θ_ref from the start (planar; the channel's is its
        centre line). Done in the MJCF: MuJoCo does not re-orient world-body sites at run time."""
        site = root.find("site", "heading_ref")
        if site is None or self.kind == "channel":
            return
        h = self.heading_ref
        p0 = np.array(self.p0, dtype=float)
        half = float(site.size[0])
        c = p0 + half * np.array([math.cos(h), math.sin(h)])
        site.pos = [float(c[0]), float(c[1]), float(site.pos[2])]
        site.quat = [math.cos(h / 2), 0.0, 0.0, math.sin(h / 2)]

    def frame(self, states: list[BookState], caption: str) -> np.ndarray:
        import mujoco

        for poser, s in zip(self.posers, states, strict=True):
            poser.write(self.data.qpos, s)
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera)
        img = self.renderer.render()
        return _caption(img, caption)

    def close(self) -> None:
        self.renderer.close()


def _caption(img: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw, ImageFont

    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    try:
        font = ImageFont.load_default(size=max(12, img.shape[0] // 30))
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    draw.rectangle([0, 0, img.shape[1], img.shape[0] // 22 + 10], fill=(0, 0, 0))
    draw.text((8, 4), text, fill=(255, 255, 255), font=font)
    return np.asarray(im)


def _state(ts: dict[str, np.ndarray], i: int) -> BookState:
    return BookState(ts["theta"][i], ts["p"][i], ts["theta_dot"][i], ts["p_dot"][i])


def render_timeseries(sc: Scenario, ts: dict[str, np.ndarray], out: Path, fps: float = 30.0,
                      size: tuple[int, int] = (640, 480), camera: str = "track", speed: float | None = None,
                      ghost: tuple[Scenario, dict[str, np.ndarray]] | None = None, label: str = "",
                      rrd_rate: float = RRD_FRAME_RATE) -> VideoResult:
    """Render the logged run ``ts`` (and a ghost run) to an H.264 MP4 at ``out``."""
    import imageio_ffmpeg

    check_options(fps, speed)
    speed = auto_speed(float(ts["t"][-1])) if speed is None else speed
    rend = SceneRenderer(sc, size, camera, ghost=ghost is not None, origin=ts["p"][0])
    t = ts["t"]
    T = float(t[-1])
    n_frames = max(1, int(math.floor(T / speed * fps)) + 1)
    frame_t = np.minimum(np.arange(n_frames) * speed / fps, T)
    idx = np.searchsorted(t, frame_t - 1e-9).clip(0, len(t) - 1)
    gidx = None
    if ghost is not None:
        gt = ghost[1]["t"]
        gidx = np.searchsorted(gt, frame_t - 1e-9).clip(0, len(gt) - 1)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = imageio_ffmpeg.write_frames(str(out), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         quality=7, macro_block_size=2, ffmpeg_log_level="error")
    writer.send(None)
    rrd_t, rrd_f = [], []
    next_rrd = 0.0
    t0 = time.perf_counter()
    try:
        for k in range(n_frames):
            states = [_state(ts, int(idx[k]))]
            if ghost is not None and gidx is not None:
                states.append(_state(ghost[1], int(gidx[k])))
            cap = f"t = {frame_t[k]:7.2f} s   {label}" + (f"   x{speed:g}" if speed != 1 else "")
            img = rend.frame(states, cap)
            writer.send(np.ascontiguousarray(img))
            if frame_t[k] >= next_rrd - 1e-9:
                rrd_t.append(float(frame_t[k]))
                rrd_f.append(img)
                next_rrd += 1.0 / rrd_rate
    finally:
        writer.close()
        rend.close()
    wall = time.perf_counter() - t0
    return VideoResult(out, n_frames, size, fps, n_frames / wall if wall > 0 else 0.0,
                       np.array(rrd_t), rrd_f)


def render_run(run_dir: Path, out: Path, ghost_dir: Path | None = None, **kw) -> VideoResult:
    """Render a run folder to ``out``; ``ghost_dir`` overlays a second run."""
    from snake_mj.outputs import runfolder

    run = runfolder.read_run(run_dir)
    label = f"{run.metrics['scenario']} ({run.metrics['engine']})"
    ghost = None
    if ghost_dir is not None:
        g = runfolder.read_run(ghost_dir)
        ghost = (g.scenario, g.timeseries)
        label += f"  vs ghost: {g.metrics['scenario']} ({g.metrics['engine']})"
    return render_timeseries(run.scenario, run.timeseries, out, ghost=ghost, label=label, **kw)
