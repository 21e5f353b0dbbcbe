"""The control loop, the scenario catalog, run outputs and the command line (issue 5)."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from snake_mj.cli import main
from snake_mj.errors import ScenarioError
from snake_mj.scenarios import catalog_names, load
from snake_mj.schedules import FrictionSchedule, ch2_polynomial

METRIC_KEYS = [
    "scenario", "engine", "controller", "duration_s", "control_dt_s", "physics_dt_s", "seed", "offset", "kappa",
    "version", "final_cm", "distance_m", "path_length_m", "mean_vt_mps", "rms_head_angle_error_rad",
    "max_abs_head_angle_error_rad", "rms_vt_error_mps", "mean_vt_error_mps", "rms_vhc_norm_rad",
    "final_vhc_norm_rad", "mean_torque_norm_nm", "max_torque_norm_nm", "torque_saturation_fraction",
    "mechanical_energy_j", "max_gait_frequency_radps", "mean_gait_frequency_radps", "wall_time_s",
    "real_time_factor", "control_steps", "min_total_normal_force_ratio", "max_total_normal_force_ratio",
    "contact_loss_fraction", "nan_detected", "scenario_file", "rms_head_angle_error_rad_all",
    "rms_vt_error_mps_all",
]
SPEC_CATALOG = ["gait", "ch2-baseline", "ch2-smc", "ch2-asmc", "ch3-tdc", "ch4-tdc", "ch4-artdc", "ch5-baseline",
                "ch5-flat", "ch5-flat-arc", "ch6-channel", "ch6-channel-arc", "ex-double-pendulum",
                "ex-wmr-circle", "ex-wmr-cubic"]
PROJECT_SCENARIOS = ["ch6-channel-mismatch"]  # the project's own comparison cases (not in spec 40)
RERUN = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")


def _run(tmp: Path, name: str, engine: str, *sets: str, duration: float = 1.0) -> Path:
    out = tmp / f"{name}-{engine}"
    rc = main(["run", name, "--engine", engine, "--duration", str(duration), "--out", str(out), "--quiet",
               *[a for s in sets for a in ("--set", s)]])
    assert rc == 0
    return out


def test_catalog_has_every_spec_scenario() -> None:
    assert sorted(SPEC_CATALOG + PROJECT_SCENARIOS) == catalog_names()
    for name in SPEC_CATALOG + PROJECT_SCENARIOS:
        load(name)  # every file resolves with strict keys


def test_ch2_schedule_is_continuous_and_bounded() -> None:
    """Book §2.5.1 (Fig. 2.3): continuous at 100 s and 200 s, c_t ∈ [0.1, 0.5], c_n ∈ [0.6, 3]."""
    for tb in (100.0, 200.0):
        a, b = ch2_polynomial(tb - 1e-9), ch2_polynomial(tb + 1e-9)
        assert a == pytest.approx(b, abs=1e-6)
    ts = np.linspace(0, 300, 3001)
    c = np.array([ch2_polynomial(t) for t in ts])
    assert c[:, 0].min() == pytest.approx(0.1) and c[:, 0].max() == pytest.approx(0.5, abs=1e-9)
    assert c[:, 1].min() == pytest.approx(0.6) and c[:, 1].max() == pytest.approx(3.0, abs=1e-9)
    assert ch2_polynomial(400.0) == ch2_polynomial(300.0)


@pytest.mark.parametrize("kind", ["ch2", "ch4-random", "constant"])
def test_a_blocks_friction_is_the_schedules_calls_bit_for_bit(kind) -> None:
    """A compiled block's friction input (block_friction; the ch2 profile and the random schedule's
    lookup compiled) is what the schedule's calls in time order return, to the bit: every period of
    0-330 s at Te = 1 ms in blocks of 9, alone and between the calls of the logged periods as in the
    loop (the random schedule's draws shared by both), and for ch2 the branches' edges at 100 s and
    200 s, the clamp beyond 300 s, t < 0, −0.0 and NaN. Only the random schedule has draws to give."""
    from snake_mj.robots.snake._friction_kernel import block_friction

    dt, count = 1e-3, 9
    a, b, mixed = (FrictionSchedule(kind, resample_s=0.25, seed=3) for _ in range(3))
    for k0 in range(1, 330_000, 10):
        want = np.array([a((k0 + j) * dt) for j in range(count)])
        got = block_friction(b, k0, count, dt)
        assert got.shape == (count, 2) and got.tobytes() == want.tobytes(), (kind, k0)
        assert mixed((k0 - 1) * dt) == a((k0 - 1) * dt), (kind, k0 - 1)  # the logged period's call
        assert block_friction(mixed, k0, count, dt).tobytes() == want.tobytes(), (kind, k0)
    edges = (-1.0, -0.0, 0.0, 99.99999999999999, 100.0, 100.00000000000001, 200.0, 200.00000000000003, 300.0,
             1e9, float("nan"))
    if kind != "ch4-random":  # only the random schedule has draws to look up
        with pytest.raises(ValueError, match=kind):
            b.draws_until(1.0)
    for t in edges if kind == "ch2" else ():  # the polynomial's branches (the others hold values)
        assert np.array([a(t)]).tobytes() == block_friction(b, 1, 1, t).tobytes(), (kind, t)


def test_ch2_profile_is_the_printed_polynomial_with_pythons_power_bit_for_bit() -> None:
    """ch2_polynomial (math.pow with the exponents as arguments, so that compiled code keeps the
    same pow) against book §2.5.1's polynomials written with Python's ``**``, every 1 ms of 0-300 s."""
    for t in np.arange(300_001) * 1e-3:
        t = float(t)
        book = ((-8e-7 * t**3 + 1.2e-4 * t**2 + 0.1, -4.8e-6 * t**3 + 7.2e-4 * t**2 + 0.6) if t <= 100 else
                (0.5, 3.0) if t <= 200 else
                (8e-7 * t**3 - 6e-4 * t**2 + 0.144 * t - 10.7, 4.8e-6 * t**3 - 0.0036 * t**2 + 0.864 * t - 64.2))
        assert book == ch2_polynomial(t), t


def test_ch4_random_is_seeded_and_in_range() -> None:
    a = FrictionSchedule("ch4-random", resample_s=1.0, seed=7)
    b = FrictionSchedule("ch4-random", resample_s=1.0, seed=7)
    c = FrictionSchedule("ch4-random", resample_s=1.0, seed=8)
    ts = np.arange(0, 50, 0.25)
    va, vb, vc = ([s(t) for t in ts] for s in (a, b, c))
    assert va == vb and va != vc
    v = np.array(va)
    assert v[:, 0].min() >= 0.1 and v[:, 0].max() <= 0.5 and v[:, 1].min() >= 0.6 and v[:, 1].max() <= 3.0
    assert v[0].tolist() == v[3].tolist() and v[0].tolist() != v[4].tolist()  # held for 1 s


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_same_seed_same_timeseries(tmp_path: Path, engine: str) -> None:
    """Reproducible runs: the same seed gives bit-identical timeseries.npz (random friction)."""
    sets = ("friction.schedule=ch4-random", "seed=3")
    a = _run(tmp_path / "a", "ch2-baseline", engine, *sets)
    b = _run(tmp_path / "b", "ch2-baseline", engine, *sets)
    c = _run(tmp_path / "c", "ch2-baseline", engine, "friction.schedule=ch4-random", "seed=4")
    with np.load(a / "timeseries.npz") as za, np.load(b / "timeseries.npz") as zb, np.load(c / "timeseries.npz") as zc:
        assert za.files == zb.files
        for k in za.files:
            assert np.array_equal(za[k], zb[k], equal_nan=True), k
        assert not np.array_equal(za["ct"], zc["ct"])


def test_outputs_are_complete(tmp_path: Path) -> None:
    """metrics.json has every key (finite or null), timeseries.npz the arrays, scenario.toml resolves."""
    for name, engine in (("gait", "mujoco"), ("ch2-baseline", "analytic"), ("ch6-channel", "mujoco")):
        out = _run(tmp_path, name, engine, duration=0.5)
        m = json.loads((out / "metrics.json").read_text())
        for k in METRIC_KEYS:
            assert k in m, k
            v = m[k]
            for x in v if isinstance(v, list) else [v]:
                assert x is None or not isinstance(x, float) or math.isfinite(x), k
        assert m["status"] == "completed" and m["engine"] == engine
        assert m["provenance"]["packages"]["mujoco"] and m["metrics_schema"] >= 2
        with np.load(out / "timeseries.npz") as z:
            planar = ("ct", "cn") if name != "ch6-channel" else ()
            for k in ("t", "theta", "theta_dot", "p", "p_dot", "tau", "h", "lam", "lam_dot", "head_angle_error",
                      "vt", "vn", "vt_error", *planar):
                assert k in z.files, (name, k)
            n = z["theta"].shape[1]
            assert z["tau"].shape[1] == n - 1 and z["p"].shape[1] == 2
            assert np.allclose(np.diff(z["t"]), 0.01)
        again = load(str(out / "scenario.toml"))
        assert again.data == tomllib.loads(m["scenario_file"])
        figs = {p.name for p in (out / "figures").glob("*.png")}
        assert {"cm_path.png", "head_angle_error.png", "vt_error.png", "vhc_norm.png", "torque_norm.png"} <= figs


def test_rrd_verifies_and_reads_back(tmp_path: Path) -> None:
    """run.rrd passes `rerun rrd verify` and holds the scene and plot entities."""
    from snake_mj.outputs.rerun_log import read_entities

    for name in ("gait", "ch6-channel"):
        out = _run(tmp_path, name, "mujoco", duration=0.5)
        r = subprocess.run([RERUN, "rrd", "verify", str(out / "run.rrd")], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        ents = read_entities(out / "run.rrd")
        need = {"/world/snake/link_1", "/world/snake/link_10", "/world/cm_path", "/world/head_path", "/world/reference",
                "/plots/head_angle_error", "/plots/vt_error", "/plots/torque_norm"}
        need |= {"/world/walls"} if name == "ch6-channel" else {"/world/ground"}
        assert need <= ents, need - ents


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["run", "no-such-scenario"], "no-such-scenario: unknown scenario"),
        (["run", "gait", "--set", "robot.wings=2"], "robot.wings: unknown key"),
        (["run", "gait", "--set", "controller.kp_x=2"], "controller.kp_x: unknown key"),
        (["run", "gait", "--set", "robot.n=ten"], "robot.n: bad value 'ten'"),
        (["run", "gait", "--set", "duration_s=[1, 2]"], "duration_s: bad value"),
        (["run", "gait", "--set", "robot.n=1"], "robot.n: bad value 1"),
        (["run", "gait", "--duration", "-5"], "--duration -5.0"),
        (["run", "gait", "--set", "control_dt_s=0.0015"], "control_dt_s: bad value 0.0015"),
        (["run", "gait", "--set", "robot.mass_kg=-1"], "robot.mass_kg"),
        (["run", "ex-double-pendulum", "--set", "controller.kind=wmr"], "controller.kind: 'wmr' does not drive"),
        (["run", "ex-wmr-circle", "--set", "reference.trajectory=spiral"], "reference.trajectory"),
        (["run", "ex-wmr-circle", "--set", "controller.a4=-7"], "controller.a1..a4"),
        (["run", "ex-double-pendulum", "--set", "initial.theta_rad=[1.0]"], "initial.theta_rad"),
        (["run", "ex-double-pendulum", "--set", "robot.link_length_m=0"], "robot.link_length_m"),
        (["run", "gait", "--engine", "analytic", "--set", "analytic.substeps=0"], "analytic.substeps"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, needle, capsys, tmp_path: Path) -> None:
    rc = main([*argv, "--out", str(tmp_path / "x"), "--quiet"] if argv[0] == "run" else argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len([e for e in err if "warning" not in e]) == 1 and needle in err[-1]
    assert "Traceback" not in "\n".join(err)


def test_bad_input_in_a_subprocess_has_no_traceback() -> None:
    r = subprocess.run([sys.executable, "-m", "snake_mj", "run", "gait", "--set", "robot.n=1"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_unstable_gain_exits_3_and_keeps_partial_outputs(tmp_path: Path, capsys) -> None:
    out = tmp_path / "div"
    rc = main(["run", "gait", "--engine", "analytic", "--set", "controller.kd_t=50", "--set",
               "robot.torque_limit_nm=inf", "--duration", "5", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 3 and "diverged" in err and "theta_dot" in err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "diverged" and m["control_steps"] < 5000
    with np.load(out / "timeseries.npz") as z:
        assert len(z["t"]) >= 1
    assert (out / "run.rrd").exists() and (out / "figures" / "cm_path.png").exists()


def test_compare_overlays_runs(tmp_path: Path) -> None:
    a = _run(tmp_path, "gait", "mujoco", duration=0.5)
    b = _run(tmp_path, "gait", "analytic", duration=0.5)
    assert main(["compare", str(a), str(b), "--out", str(tmp_path / "cmp")]) == 0
    md = (tmp_path / "cmp" / "compare.md").read_text()
    assert "gait (mujoco)" in md and "gait (analytic)" in md
    table = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert len(table) == 2 and table[0]["distance_m"] != table[1]["distance_m"]
    assert (tmp_path / "cmp" / "figures" / "cm_path.png").exists()


def test_controllers_do_not_import_mujoco() -> None:
    code = "import sys, controllers; assert 'mujoco' not in sys.modules, 'controllers imported mujoco'"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_controller_reset_restarts_identically() -> None:
    from conftest import loop_measurement

    from controllers import Reference
    from snake_mj import build

    sc = load("ch2-baseline")
    c = build.make_controller(sc)
    meas = loop_measurement(0.0, np.zeros(10), np.zeros(10), np.zeros(2), np.zeros(2), np.zeros(9),
                            Reference(heading=-0.785, speed=0.05))
    first = c.step(meas).tau
    for _ in range(5):
        c.step(meas)
    c.reset()
    assert np.array_equal(c.step(meas).tau, first)


def test_override_parsing() -> None:
    sc = load("ch2-baseline", ["controller.KP=20", "friction.schedule=constant", "reference.speed_mps=0.1",
                               "robot.torque_limit_nm=inf"])
    assert sc["controller"]["KP"] == 20.0 and sc["friction"]["schedule"] == "constant"
    assert math.isinf(sc["robot"]["torque_limit_nm"])
    with pytest.raises(ScenarioError, match="friction.schedule"):
        load("ch2-baseline", ["friction.schedule=weekly"])


def test_bench_case_rows_have_their_baselines() -> None:
    """A bench case measures the closed loop and its baselines in the same process: both engines
    against the replayed physics floor (MuJoCo: bare mj_step calls; analytic: the plant's own
    step), the analytic engine also against the numpy path (no timing asserts)."""
    from snake_mj.experiments.bench import Case, run_case, scaling_ratios

    m = run_case(Case("t-mujoco", "ch2-baseline", "mujoco", 10, 0.2))
    a = run_case(Case("t-analytic", "ch2-baseline", "analytic", 10, 0.2, numpy_duration_s=0.05))
    for r in (m, a):
        assert r["status"] == "completed" and r["steps"] == 200 and r["per_step_us"] > 0 and r["peak_rss_mb"] > 0
    assert m["floor_per_step_us"] > 0 and m["ratio_to_floor"] == pytest.approx(
        m["per_step_us"] / m["floor_per_step_us"]
    )
    assert m["ratio_to_numpy"] is None and a["floor_per_step_us"] > 0
    assert a["ratio_to_floor"] == pytest.approx(a["per_step_us"] / a["floor_per_step_us"])
    # the replay's solver iterations: CG on 20 ground contacts iterates every step (about 2.5 for C1)
    assert 1.0 <= m["solver_iterations"] <= 100 and a["solver_iterations"] is None
    assert a["ratio_to_numpy"] == pytest.approx(a["numpy_per_step_us"] / a["per_step_us"])
    rows = [dict(r, group="scaling", n=n, per_step_us=c) for r, n, c in ((m, 10, 2.0), (m, 20, 3.0))]
    assert scaling_ratios(rows) == {"ch2-baseline-mujoco": {10: 1.0, 20: 1.5}}
    bad = run_case(Case("t-bad", "ch2-baseline", "mujoco", 10, 0.2, ("robot.n=1",)))
    assert bad["status"] == "failed" and "robot.n" in bad["error"]


def test_bench_times_each_floor_replay_right_after_its_loop(monkeypatch) -> None:
    """The timed repeats alternate loop and floor replay, so that the fastest of each comes from the
    same stretch of the machine's load; the case's numbers are the fastest of each."""
    from snake_mj.experiments import bench

    calls: list[str] = []
    loop, floor = bench._loop, bench._floor

    def spy_loop(sc, engine, record):
        calls.append("recorded run" if record else "loop")
        return loop(sc, engine, record)

    def spy_floor(sc, engine, rec):
        once, iterations = floor(sc, engine, rec)

        def timed() -> float:
            calls.append("floor")
            return once()

        return timed, iterations

    monkeypatch.setattr(bench, "_loop", spy_loop)
    monkeypatch.setattr(bench, "_floor", spy_floor)
    for engine in ("mujoco", "analytic"):
        calls.clear()
        r = bench.run_case(bench.Case(f"t-{engine}", "ch2-baseline", engine, 10, 0.1, repeats=3))
        timed = len(calls) - calls[::-1].index("recorded run")  # after the floor's recording
        assert calls[timed:timed + 6] == ["loop", "floor"] * 3, calls
        assert len(r["per_step_us_all"]) == 3 == len(r["floor_per_step_us_all"])
        assert r["per_step_us"] == min(r["per_step_us_all"])
        assert r["floor_per_step_us"] == min(r["floor_per_step_us_all"])


def test_controller_cost_ratio_is_against_c1_or_c8_on_the_same_engine() -> None:
    from snake_mj.experiments.bench import add_ratio_to_baseline

    rows = [
        dict(
            name="ch2-baseline-mujoco",
            scenario="ch2-baseline",
            engine="mujoco",
            group="main",
            per_step_us=100.0,
            floor_per_step_us=40.0,
        ),
        dict(name="ch2-baseline-analytic", scenario="ch2-baseline", engine="analytic", group="main", per_step_us=50.0),
        dict(name="ch6-channel-analytic", scenario="ch6-channel", engine="analytic", group="main", per_step_us=200.0),
        dict(
            name="ch2-baseline-analytic-coulomb",
            scenario="ch2-baseline",
            engine="analytic",
            group="main",
            per_step_us=55.0,
        ),
        dict(
            name="ch3-tdc-mujoco",
            scenario="ch3-tdc",
            engine="mujoco",
            group="controllers",
            per_step_us=250.0,
            floor_per_step_us=100.0,
        ),
        dict(name="ch3-tdc-analytic", scenario="ch3-tdc", engine="analytic", group="controllers", per_step_us=150.0),
        dict(
            name="ch6-channel-arc-analytic",
            scenario="ch6-channel-arc",
            engine="analytic",
            group="controllers",
            per_step_us=300.0,
        ),
        dict(name="ch4-artdc-analytic", scenario="ch4-artdc", engine="analytic", group="controllers", per_step_us=None),
    ]
    add_ratio_to_baseline(rows)
    assert [r.get("ratio_to_baseline") for r in rows] == [1.0, 1.0, 1.0, None, 2.5, 3.0, 1.5, None]
    assert rows[6]["baseline"] == "ch6-channel" and rows[4]["baseline"] == "ch2-baseline"
    # above each run's own physics floor: (250 − 100) / (100 − 40); none on the analytic engine
    assert rows[4]["excess_ratio_to_baseline"] == pytest.approx(2.5) and rows[5]["excess_ratio_to_baseline"] is None
