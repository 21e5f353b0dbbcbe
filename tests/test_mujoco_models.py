"""MJCF models: shipped files, warning-free stepping, conventions and bad input (issue 3)."""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from snake_mj.analytic.chain import ChainModel
from snake_mj.errors import ParameterError
from snake_mj.mjcf import compile_model
from snake_mj.params import ChannelParams, RobotParams, channel_robot
from snake_mj.robots.snake.mjcf import ChannelMJCF, PlanarMJCF, build_channel, build_planar
from snake_mj.robots.snake.plant.mujoco_planar import MujocoPlanarPlant
from snake_mj.state import BookState

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import generate_models  # noqa: E402

NUM = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
WALL_FORCE_RTOL = 1e-6
"""Shipped vs builder wall force curves (N, per pair, on 0.2-10 mm): the fit moves by about 2e-9
from one machine to the next (tests/test_contact_fit.py), the file keeps 10 digits."""
OTHER_RTOL = 1e-7
"""Every other number of the shipped files (geometry, inertia, the per-body scaled friction
references, which depend on MuJoCo's body_invweight0): equal up to printing, not last digits."""


def _structure(text: str) -> str:
    return NUM.sub("#", text)


def _wall_force_curves(model: mujoco.MjModel) -> np.ndarray:
    """Static force of every wall pair at penetrations 0.2-10 mm (rows: pairs)."""
    from snake_mj.robots.snake.contact_fit import mujoco_static_force

    xs = np.geomspace(2e-4, 1e-2, 40)
    inv = np.maximum(model.body_invweight0[model.geom_bodyid[model.pair_geom1], 0],
                     model.body_invweight0[model.geom_bodyid[model.pair_geom2], 0])  # the link's (walls: 0)
    return np.array([mujoco_static_force(xs, -model.pair_solref[i, 0], tuple(model.pair_solimp[i]), inv[i])
                     for i in range(model.npair)])


def model_drift(shipped: str, built: str) -> list[str]:
    """What differs between a shipped MJCF text and the builder's: the same elements and attributes
    exactly (numbers masked), the wall contacts' static force curves within WALL_FORCE_RTOL, every
    other number within OTHER_RTOL. Empty when they agree."""
    if _structure(shipped) != _structure(built):
        return ["structure differs"]
    problems = []
    ship, new = mujoco.MjModel.from_xml_string(shipped), mujoco.MjModel.from_xml_string(built)
    wall = [i for i in range(ship.npair) if mujoco.mj_id2name(ship, mujoco.mjtObj.mjOBJ_PAIR, i).startswith("wall")]
    if wall:
        a, b = _wall_force_curves(ship)[wall], _wall_force_curves(new)[wall]
        worst = float(np.max(np.abs(a / b - 1.0)))
        if worst > WALL_FORCE_RTOL:
            problems.append(f"wall force curves differ by {worst:.2e} relative")
    # every other number: the wall pairs' solref/solimp are masked (compared through behaviour above)
    mask = re.compile(r'(<pair name="wall[^>]*?)(solref="[^"]*")([^>]*?)(solimp="[^"]*")')
    x = np.array([float(v) for v in NUM.findall(mask.sub(r"\1\3", shipped))])
    y = np.array([float(v) for v in NUM.findall(mask.sub(r"\1\3", built))])
    bad = ~np.isclose(x, y, rtol=OTHER_RTOL, atol=1e-12)
    if bad.any():
        problems.append(f"{int(bad.sum())} numbers differ, first {x[bad][0]!r} vs {y[bad][0]!r}")
    return problems


def test_shipped_models_match_builder() -> None:
    """models/*.xml are what scripts/generate_models.py writes (no hand edits, no drift), compared
    by structure and behaviour, never by last digits (see :func:`model_drift`)."""
    for name, text in generate_models.model_texts().items():
        path = ROOT / "models" / name
        assert path.exists(), f"{path} missing: run scripts/generate_models.py"
        assert not model_drift(path.read_text(), text), f"{name} drifted ({model_drift(path.read_text(), text)}): " \
                                                        "run scripts/generate_models.py"


def test_drift_check_catches_real_changes() -> None:
    """The drift check is not vacuous: a 1e-4 change of one wall stiffness, of the fitted width, of
    a link mass, or a removed attribute is reported; a change of the wall stiffness at 1e-8 (what a
    refit on another CPU moves) is not."""
    text = (ROOT / "models" / "channel_snake.xml").read_text()
    m = re.search(r'(<pair name="wall_left_3"[^>]*?solref=")(-?[\d.eE+-]+)', text)
    stiffer = text[: m.start(2)] + repr(float(m.group(2)) * (1 + 1e-4)) + text[m.end(2):]
    assert model_drift(stiffer, text) and "wall force" in model_drift(stiffer, text)[0]
    w = re.search(r'solimp="\S+ \S+ (\S+)', text).group(1)
    wider = text.replace(f" {w} ", f" {float(w) * (1 + 1e-4)!r} ")
    assert model_drift(wider, text)
    mass = re.search(r'mass="([\d.]+)"', text)
    heavier = text[: mass.start(1)] + repr(float(mass.group(1)) * (1 + 1e-4)) + text[mass.end(1):]
    assert any("numbers differ" in p for p in model_drift(heavier, text))
    last_digits = text[: m.start(2)] + repr(float(m.group(2)) * (1 + 1e-8)) + text[m.end(2):]
    assert model_drift(last_digits, text) == []
    assert model_drift(text.replace(' margin="0.001"', "", 1), text) == ["structure differs"]
    assert model_drift(text, text) == []


@pytest.mark.parametrize("path", sorted((ROOT / "models").glob("*.xml")), ids=lambda p: p.name)
def test_every_model_steps_without_warnings(path: Path) -> None:
    """Menagerie-style: compile and step 2 s with no MuJoCo warning."""
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    for _ in range(int(round(2.0 / m.opt.timestep))):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning), [(i, w.number) for i, w in enumerate(d.warning) if w.number]
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))


@pytest.mark.parametrize("n", [2, 3, 10, 25])
def test_builder_for_any_n(n: int) -> None:
    m = compile_model(build_planar(RobotParams(n=n)))
    assert m.nu == n - 1 and m.npair == n and m.nbody == n + 1
    m = compile_model(build_channel(channel_robot(n=n)))
    assert m.nu == n - 1 and m.npair == 2 * n


def test_hinge_angle_is_book_joint_angle_and_motor_is_book_torque() -> None:
    """joint_i = φ_i = θ_i − θ_{i+1}; motor_i = τ_i on link i from link i+1 (both signs).

    Checked against the analytic chain (book eq. 1.8) with friction off: the accelerations of
    MuJoCo and of M θ̈ = W θ̇² + Dᵀ τ agree for τ of either sign on each joint.
    """
    robot = RobotParams(n=4, torque_limit=math.inf)
    chain = ChainModel(robot)
    rng = np.random.default_rng(3)
    theta = rng.uniform(-1, 1, 4)
    theta_dot = rng.normal(size=4)
    plant = MujocoPlanarPlant(robot=robot)
    plant.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    plant.model.opt.gravity[:] = 0
    plant._write(BookState(theta, [0.3, -0.2], theta_dot, [0.1, 0.05]), 0.0)
    # body yaw of link i equals θ_i
    for i in range(1, 5):
        b = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_BODY, f"link_{i}")
        R = plant.data.xmat[b].reshape(3, 3)
        assert math.atan2(R[1, 0], R[0, 0]) == pytest.approx(theta[i - 1], abs=1e-12)
    for j in range(3):
        for sign in (1.0, -1.0):
            tau = np.zeros(3)
            tau[j] = 2.0 * sign
            plant.data.ctrl[plant.act] = tau
            mujoco.mj_forward(plant.model, plant.data)
            qacc = plant.data.qacc
            phi_ddot = qacc[plant.v_phi]
            theta_n_ddot = qacc[plant.v_yaw]
            theta_ddot = theta_n_ddot + np.concatenate([np.cumsum(phi_ddot[::-1])[::-1], [0.0]])
            ref, _ = chain.accelerations(theta, theta_dot, np.zeros(4), np.zeros(4), 0.0, tau)
            assert np.allclose(theta_ddot, ref, atol=1e-9)


def test_contact_frame_first_tangent_along_link() -> None:
    """Capsule-on-plane contacts keep the first tangent along the link at any yaw."""
    for contact in ("point", "capsule"):
        plant = MujocoPlanarPlant(planar=PlanarMJCF(contact=contact))
        theta = np.linspace(0, 2.5, 10)
        plant.reset(BookState(theta, [0, 0], np.zeros(10), np.zeros(2)))
        d = plant.data
        assert d.ncon == (10 if contact == "point" else 20) or d.ncon >= 10
        for c in range(d.ncon):
            con = d.contact[c]
            g = con.geom2 if plant.geom_to_link[con.geom2] >= 0 else con.geom1
            link = plant.geom_to_link[g]
            t1 = con.frame[3:6]
            assert np.allclose(np.abs(t1 @ [np.cos(theta[link]), np.sin(theta[link]), 0]), 1, atol=1e-9)


def test_bad_input_names_the_field() -> None:
    with pytest.raises(ParameterError, match="robot.n"):
        RobotParams(n=1)
    with pytest.raises(ParameterError, match="robot.contact"):
        PlanarMJCF(contact="sphere")
    with pytest.raises(ParameterError, match="mujoco.radius"):
        PlanarMJCF(radius=0.0)
    with pytest.raises(ParameterError, match="mujoco.radius"):
        build_planar(RobotParams(), PlanarMJCF(radius=0.08))  # thicker than the link is long
    with pytest.raises(ParameterError, match="mujoco.timestep"):
        PlanarMJCF(timestep=-1e-3)
    with pytest.raises(ParameterError, match="mujoco.mu"):
        PlanarMJCF(mu=(-0.1, 0.6))
    with pytest.raises(ParameterError, match="mujoco.thickness"):
        ChannelMJCF(thickness=0.0)
    with pytest.raises(ParameterError, match="channel.mu_fric"):
        ChannelParams(mu_fric=-0.5)
    with pytest.raises(ParameterError, match="robot.half_length"):
        build_channel(RobotParams(), ChannelParams())  # l = 0.07 ≠ b = 0.1
    assert issubclass(ParameterError, ValueError)
