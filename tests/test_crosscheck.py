"""Engine cross-check: MuJoCo against the analytic model under matched assumptions (issue 4).

A shortened case set (6 s instead of 20 s, for CI time) with the thresholds of the full check:
planar point contact max CM gap ≤ 5 % of the distance travelled, head-angle RMS gap ≤ 0.05 rad;
the same for the book's C8 in closed loop in the channel (the book's wall law and damping on both
engines; 2.5 % at 6 s, 1.3 % at 20 s, measured).
The full default set runs with ``snake-mj crosscheck`` (see the README's model-fidelity section).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from snake_mj.cli import main
from snake_mj.experiments import crosscheck
from snake_mj.experiments.crosscheck import Case

SHORT = (
    Case("gait-mu-0.1-0.6", "gait"),
    Case("gait-mu-0.05-0.3", "gait", ("friction.ct=0.25", "friction.cn=1.5")),
    Case("gait-n5", "gait", ("robot.n=5",)),
    Case("channel-gait", "gait", ("robot.kind=channel", "friction.wall=ratchet"), threshold=None,
         head_threshold=None),
    Case("channel-c8", "ch6-channel"),
)


@pytest.mark.slow
def test_short_crosscheck_meets_thresholds(tmp_path: Path) -> None:
    res = crosscheck.run(SHORT, duration_s=6.0, out=tmp_path)
    for name, g in res.cases.items():
        assert g["distance_mujoco_m"] > 0.005, name  # something to compare
        if name.startswith("gait") or name == "channel-c8":
            assert g["max_cm_gap_ratio"] <= 0.05, (name, g["max_cm_gap_ratio"])
            assert g["rms_head_angle_gap_rad"] <= 0.05, (name, g["rms_head_angle_gap_rad"])
            assert g["forward_speed_ratio"] == pytest.approx(1.0, abs=0.05)
    doc = json.loads((tmp_path / "crosscheck.json").read_text())
    assert doc["worst_max_cm_gap_ratio"] == max(c["max_cm_gap_ratio"] for c in doc["cases"].values())
    for name in res.cases:
        for kind in ("cm_path", "head_angle", "joint_gap"):
            assert (tmp_path / "figures" / f"{name}_{kind}.png").exists()


def test_matched_assumptions() -> None:
    from snake_mj.build import matched_assumptions
    from snake_mj.scenarios import load

    sc = matched_assumptions(load("gait", ["robot.contact=capsule"]))
    assert sc["analytic"]["friction_law"] == "coulomb"
    assert sc["analytic"]["contact_s"] == pytest.approx(0.07 - 0.02)
    # MuJoCo applies the book's wall law itself: the analytic side keeps it
    sc = matched_assumptions(load("gait", ["robot.kind=channel"]))
    assert sc["friction"]["wall"] == "book"
    # MuJoCo's own friction cone only resists slip: the analytic side gets the ratchet law it realizes
    sc = matched_assumptions(load("gait", ["robot.kind=channel", "mujoco.wall_friction=native"]))
    assert sc["friction"]["wall"] == "ratchet"


def test_crosscheck_cli_rejects_bad_input(capsys) -> None:
    assert main(["crosscheck", "no-such", "--out", "/tmp/x"]) == 2
    assert main(["crosscheck", "--duration", "-1"]) == 2
    err = capsys.readouterr().err
    assert "unknown scenario" in err and "--duration" in err


def test_gaps_of_a_robot_without_joints_or_forward_speed() -> None:
    """The side examples' cross-check: one heading angle (a whole turn is no gap), no v_t, no
    joint angles (null, not NaN)."""
    from snake_mj.experiments.crosscheck import gaps

    t = np.linspace(0, 1, 11)
    p = np.column_stack([t, 0 * t])
    a = {"t": t, "p": p, "theta": np.zeros((11, 1))}
    m = {"t": t, "p": p + [0.0, 0.01], "theta": np.full((11, 1), 2 * np.pi + 0.1)}
    g = gaps(m, a)
    assert g["max_cm_gap_m"] == pytest.approx(0.01)
    assert g["rms_head_angle_gap_rad"] == pytest.approx(0.1) and g["max_angle_gap_rad"] == pytest.approx(0.1)
    assert g["forward_speed_ratio"] is None and g["rms_joint_angle_gap_rad"] is None


def test_a_case_that_diverges_on_one_engine_is_a_row_and_exits_3(tmp_path: Path, capsys) -> None:
    """Through the process pool: the analytic run of a nearly inertia-free snake diverges in
    2 ms (its RK4 substeps follow the friction, not the joint PD), MuJoCo's completes."""
    from snake_mj.scenarios import load

    path = tmp_path / "stiff.toml"
    path.write_text(load("gait", ["robot.inertia_kgm2=1e-6", "duration_s=0.3"]).to_toml())
    rc = main(["crosscheck", str(path), "--workers", "2", "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert rc == 3 and "Traceback" not in err
    assert "stiff on analytic: diverged: simulation diverged at t = 0.0020 s" in err
    assert "analytic: diverged" in out
    row = json.loads((tmp_path / "out" / "crosscheck.json").read_text())["cases"]["stiff"]
    assert row["status_mujoco"] == "completed" and row["reason_mujoco"] == ""
    assert row["status_analytic"] == "diverged" and "state[0] = nan" in row["reason_analytic"]
    assert row["passed"] is False and row["max_cm_gap_ratio"] is None
