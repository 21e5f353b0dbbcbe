"""The controller protocol (issue 9): your own controller by import path, strict keys, declared
signals, the applied torque in the measurement, failures that end a run as ``failed``, honest
metrics and provenance."""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from snake_mj import build
from snake_mj.api import simulate
from snake_mj.cli import main
from snake_mj.errors import ScenarioError
from snake_mj.outputs.metrics import compute
from snake_mj.scenarios import load

USER_MODULE = textwrap.dedent('''
    from dataclasses import dataclass

    import numpy as np

    from controllers import ControlOutput, Controller, Signal


    @dataclass(frozen=True)
    class Params:
        kp: float = 20.0
        mode: str = "ok"


    class Probe(Controller):
        """Joint PD towards a bent posture; ``mode`` makes it misbehave on purpose."""

        kind = "probe"
        Params = Params
        robot_kinds = ("planar", "channel")
        signals = (Signal("phi_err", "rad", "joint error"), Signal("head_angle_error", "rad", "own error"))
        seen = []

        def reset(self):
            self.k = 0

        def step(self, meas):
            self.k += 1
            Probe.seen.append(meas.tau_applied.copy())
            err = 0.3 - (-np.diff(meas.theta))
            tau = self.params.kp * err
            if self.params.mode == "raise" and self.k > 3:
                raise RuntimeError("boom")
            if self.params.mode == "nan-torque" and self.k > 3:
                tau[0] = np.nan
            if self.params.mode == "shape":
                tau = tau[:-1]
            if self.params.mode == "undeclared":
                return ControlOutput(tau, {"mystery": 1.0})
            return ControlOutput(tau, {"phi_err": float(np.linalg.norm(err)), "head_angle_error": 42.0})
''')


@pytest.fixture
def user_file(tmp_path: Path) -> Path:
    f = tmp_path / "probe_ctrl.py"
    f.write_text(USER_MODULE)
    return f


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_user_controller_from_a_file_runs_on_both_engines(tmp_path: Path, user_file: Path, engine: str) -> None:
    out = tmp_path / engine
    rc = main(["run", "gait", "--engine", engine, "--duration", "0.3", "--out", str(out), "--quiet",
               "--set", f"controller.kind={json.dumps(f'{user_file}:Probe')}", "--set", "controller.kp=10"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "completed" and m["controller"] == f"{user_file}:Probe"
    with np.load(out / "timeseries.npz") as z:
        assert "phi_err" in z.files
        # the controller's own head_angle_error is kept under a prefix, the task's is not replaced
        assert np.all(z["ctrl_head_angle_error"][:-1] == 42.0)  # the final sample has no control step
        assert np.allclose(z["head_angle_error"], z["theta"][:, -1] - load("gait")["reference"]["heading_rad"])
    assert m["signals"]["phi_err"]["unit"] == "rad"


def test_user_controller_from_a_module_in_the_current_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "my_probe.py").write_text(USER_MODULE)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = load("gait", ["controller.kind='my_probe:Probe'", "duration_s=0.05"])
    assert sc["controller"] == {"kind": "my_probe:Probe", "kp": 20.0, "mode": "ok"}
    assert simulate(sc, "analytic").status == "completed"


@pytest.mark.parametrize("kind,needle", [
    ("nosuchmodule_xyz:Probe", "cannot import 'nosuchmodule_xyz'"),
    ("numpy:NotThere", "has no attribute 'NotThere'"),
    ("numpy:ndarray", "not a subclass of controllers.Controller"),
    ("/no/such/file.py:Probe", "not found"),
    ("wobbly", "unknown controller 'wobbly'"),
])
def test_bad_controller_kind_names_the_key(kind: str, needle: str) -> None:
    with pytest.raises(ScenarioError, match="controller.kind") as e:
        load("gait", [f"controller.kind={json.dumps(kind)}"])
    assert needle in str(e.value)


def test_unknown_controller_key_is_an_error_in_make_controller(user_file: Path) -> None:
    sc = load("ch2-baseline")
    sc.data["controller"]["KQ"] = 3.0  # a key that slipped past the loader
    with pytest.raises(ScenarioError, match="controller.KQ: unknown key"):
        build.make_controller(sc)
    with pytest.raises(ScenarioError, match="controller.kpp: unknown key"):
        load("gait", [f"controller.kind={json.dumps(f'{user_file}:Probe')}", "controller.kpp=1"])


def test_measurement_carries_the_applied_saturated_torque(user_file: Path) -> None:
    """τ applied during the last period after saturation (7 N m), zeros at t = 0."""
    from controllers import resolve

    probe = resolve(f"{user_file}:Probe")
    probe.seen.clear()
    sc = load("gait", [f"controller.kind={json.dumps(f'{user_file}:Probe')}", "controller.kp=1000",
                       "duration_s=0.003"])
    res = simulate(sc, "analytic")
    assert res.status == "completed" and len(probe.seen) == 3
    assert np.all(probe.seen[0] == 0.0)
    assert np.max(np.abs(probe.seen[1])) == 7.0  # 1000 × 0.3 rad saturated at the robot's limit
    assert np.array_equal(probe.seen[1], np.clip(res.timeseries["tau_cmd"][0], -7, 7))


@pytest.mark.parametrize("mode,needle", [("raise", "RuntimeError: boom"), ("nan-torque", "non-finite torque"),
                                         ("shape", "shape (8,)"), ("undeclared", "'mystery' is not declared")])
def test_failing_controller_exits_3_failed_with_partial_outputs(tmp_path: Path, user_file: Path, capsys, mode: str,
                                                                 needle: str) -> None:
    out = tmp_path / mode
    rc = main(["run", "gait", "--engine", "analytic", "--duration", "0.5", "--out", str(out), "--quiet",
               "--set", f"controller.kind={json.dumps(f'{user_file}:Probe')}", "--set", f"controller.mode={mode}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 3 and len(err) == 1 and "failed" in err[0] and "Probe" in err[0] and needle in err[0]
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "failed" and needle in m["reason"]
    with np.load(out / "timeseries.npz") as z:
        assert len(z["t"]) >= 1
    assert (out / "figures" / "cm_path.png").exists()


def test_metrics_are_null_not_zero_when_they_do_not_apply() -> None:
    """A diverged run's non-finite values and a channel's missing floor are null; an empty settling
    window of a signal is null."""
    sc = load("gait", ["controller.kd_t=50", "robot.torque_limit_nm=inf", "duration_s=5"])
    with pytest.warns(UserWarning, match="kd_t"):
        res = simulate(sc, "analytic")
    assert res.status == "diverged"
    res.timeseries["lam_dot"][:] = np.nan  # a signal that has no finite sample
    m = compute(res)
    assert m["mean_gait_frequency_radps"] is None and m["max_gait_frequency_radps"] is None
    assert all(not (isinstance(v, float) and not math.isfinite(v)) for v in m.values())
    ch = compute(simulate(load("ch6-channel", ["duration_s=0.02"]), "analytic"))
    assert ch["min_total_normal_force_ratio"] is None and ch["contact_loss_fraction"] is None
    assert ch["mujoco_warnings"] is None


def test_provenance_is_recorded() -> None:
    m = compute(simulate(load("gait", ["duration_s=0.01"]), "analytic"))
    p = m["provenance"]
    assert p["git_commit"] is None or len(p["git_commit"]) == 40
    assert (p["git_commit"] is None) == (p["source_sha256"] is not None)
    assert p["packages"]["numpy"] == np.__version__ and p["python"] and p["cpu"] and p["metrics_schema"] == 2


@pytest.mark.parametrize("base,kind", [("controllers.baseline:BaselineController", "ch2-baseline"),
                                       ("controllers.gait:GaitController", "gait"),
                                       ("controllers.flat:FlatController", "ch5-flat"),
                                       ("controllers.smc:SMCController", "ch2-smc")])
def test_a_subclass_that_overrides_step_keeps_its_own(tmp_path: Path, base: str, kind: str) -> None:
    """The book's compiled controllers bind their chosen path as the instance's step (one frame a
    step), but not over a subclass's own ``step``: a user's controller derived from a book law runs."""
    mod, cls = base.split(":")
    f = tmp_path / f"mine_{cls.lower()}.py"
    f.write_text(f"from {mod} import {cls}\nimport numpy as np\n\nclass Mine({cls}):\n    calls = 0\n\n"
                 "    def step(self, meas):\n        type(self).calls += 1\n        return super().step(meas)\n")
    from controllers import resolve

    res = simulate(load(kind, [f"controller.kind={json.dumps(f'{f}:Mine')}", "duration_s=0.005"]), "analytic")
    assert res.status == "completed" and resolve(f"{f}:Mine").calls == 5
