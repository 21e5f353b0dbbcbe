"""Off-screen rendering through EGL (issue 6). These tests render for real (CI installs Mesa EGL)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from snake_mj.cli import main
from snake_mj.outputs.rerun_log import read_entities


def frames_of(path: Path) -> tuple[dict, np.ndarray]:
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, np.stack([np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen])


def _check_video(path: Path, n_frames: int, size: tuple[int, int]) -> np.ndarray:
    meta, fr = frames_of(path)
    assert tuple(meta["size"]) == size
    assert abs(len(fr) - n_frames) <= 1
    body = fr[:, 40:, :, :].astype(float)  # below the caption bar
    assert np.all(body.reshape(len(fr), -1).std(axis=1) > 5.0)  # not blank
    return fr


@pytest.mark.parametrize("scenario,engine", [("gait", "mujoco"), ("ch6-channel", "mujoco"), ("gait", "analytic")])
def test_run_with_video(tmp_path: Path, scenario: str, engine: str) -> None:
    """2 s runs render to H.264 MP4: 61 frames of 640x480, not blank, moving snake; frames in the rrd."""
    out = tmp_path / f"{scenario}-{engine}"
    rc = main(["run", scenario, "--engine", engine, "--duration", "2", "--out", str(out), "--video", "--quiet"])
    assert rc == 0
    fr = _check_video(out / "video.mp4", 61, (640, 480))
    diff = np.abs(fr[60, 40:].astype(float) - fr[20, 40:].astype(float)).mean(axis=2)
    assert (diff > 30).sum() > 200  # the snake moved between 0.67 s and 2 s
    assert "/camera/image" in read_entities(out / "run.rrd")


@pytest.mark.parametrize("scenario,engine,entity,figures", [
    ("ex-double-pendulum", "mujoco", "/world/pendulum/link_2", ("double_pendulum.png", "vhc_error.png")),
    ("ex-wmr-cubic", "analytic", "/world/robot", ("wmr_path.png", "flat_outputs.png", "global_error.png",
                                                   "inputs.png"))])
def test_side_examples_write_the_same_run_folder(tmp_path: Path, scenario: str, engine: str, entity: str,
                                                 figures: tuple[str, ...]) -> None:
    """The side examples' run folders are the snake's: metrics, time series, the rrd with their own
    scene, the book-layout figures, and a video of the moving robot (2 s)."""
    out = tmp_path / scenario
    rc = main(["run", scenario, "--engine", engine, "--duration", "2", "--out", str(out), "--video", "--quiet"])
    assert rc == 0
    assert (out / "metrics.json").exists() and (out / "timeseries.npz").exists()
    assert {entity, "/camera/image"} <= read_entities(out / "run.rrd")
    assert all((out / "figures" / f).exists() for f in figures)
    fr = _check_video(out / "video.mp4", 61, (640, 480))
    diff = np.abs(fr[60, 40:].astype(float) - fr[5, 40:].astype(float)).mean(axis=2)
    assert (diff > 30).sum() > 200  # the robot moved


def test_render_command_size_fps_camera_and_ghost(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["run", "gait", "--duration", "1", "--out", str(a), "--quiet"]) == 0
    assert main(["run", "gait", "--engine", "analytic", "--duration", "1", "--out", str(b), "--quiet"]) == 0
    assert main(["render", str(a), "--out", str(tmp_path / "small.mp4"), "--size", "320x240", "--fps", "10",
                 "--camera", "oblique"]) == 0
    _check_video(tmp_path / "small.mp4", 11, (320, 240))
    assert main(["render", str(a), str(b), "--out", str(tmp_path / "ghost.mp4")]) == 0
    _check_video(tmp_path / "ghost.mp4", 31, (640, 480))


def test_render_bad_input_exits_2(tmp_path: Path, capsys) -> None:
    a = tmp_path / "a"
    assert main(["run", "gait", "--duration", "0.2", "--out", str(a), "--quiet"]) == 0
    assert main(["render", str(a), "--camera", "sky"]) == 2
    assert main(["render", str(a), "--size", "641x480"]) == 2
    assert main(["render", str(a), "--size", "big"]) == 2
    err = capsys.readouterr().err
    assert "camera 'sky'" in err and "641x480" in err and "WIDTHxHEIGHT" in err


def test_no_egl_is_a_clear_error(tmp_path: Path) -> None:
    """Without EGL: exit 2 and a one-line message naming the packages that provide it."""
    env = dict(os.environ, MUJOCO_GL="disable")
    r = subprocess.run([sys.executable, "-m", "snake_mj", "run", "gait", "--duration", "0.1", "--video",
                        "--out", str(tmp_path / "x"), "--quiet"], capture_output=True, text=True, env=env)
    assert r.returncode == 2, r.stderr
    assert "libegl1" in r.stderr and "Traceback" not in r.stderr


def test_mujoco_gl_defaults_to_egl_unless_set() -> None:
    code = "import os, snake_mj; print(os.environ['MUJOCO_GL'])"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.stdout.strip() == "egl"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(env, MUJOCO_GL="osmesa"))
    assert r.stdout.strip() == "osmesa"
