"""``snake-mj sweep``: combinations, hashed run folders, resume, retry, the table."""

from __future__ import annotations

import csv

import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments import sweep


def test_grid_seeds_resume_and_table(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(sweep, "_code_revision", lambda: "rev-A")
    grid = sweep.parse_grid(["controller.eta=4,12"])
    a = sweep.run("ch2-smc", grid, seeds=2, engines=("analytic",), duration_s=0.2, out=tmp_path)
    assert (a["ran"], a["skipped"]) == (4, 0) and all(r["status"] == "completed" for r in a["rows"])
    ids = {r["id"] for r in a["rows"]}
    assert ids == {p.name for p in (tmp_path / "runs").iterdir()}  # complete folders only, no temporaries
    (tmp_path / "runs" / ".tmp-0123456789abcdef-99").mkdir()  # left by an interrupted sweep
    b = sweep.run("ch2-smc", sweep.parse_grid(["controller.eta=4,12,20"]), seeds=2, engines=("analytic",),
                  duration_s=0.2, out=tmp_path)
    assert (b["ran"], b["skipped"]) == (2, 4)  # resumed: only the new point ran
    assert not (tmp_path / "runs" / ".tmp-0123456789abcdef-99").exists()
    with open(tmp_path / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and {r["controller.eta"] for r in rows} == {"4", "12", "20"}
    assert (tmp_path / "figures" / "controller_eta.png").exists()
    monkeypatch.setattr(sweep, "_code_revision", lambda: "rev-B")  # other code: nothing is reused
    c = sweep.run("ch2-smc", sweep.parse_grid(["controller.eta=4"]), seeds=1, engines=("analytic",),
                  duration_s=0.2, out=tmp_path)
    assert (c["ran"], c["skipped"]) == (1, 0)


def test_random_points_are_reproducible() -> None:
    r = sweep.parse_random(["controller.eta=1:3"])
    a, b = sweep.points({}, r, 4), sweep.points({}, r, 4)
    assert a == b and len(a) == 4 and all(1 <= p["controller.eta"] <= 3 for p in a)
    assert len(sweep.points({"x": [1, 2]}, r, 3)) == 6


def test_a_failing_run_is_retried_once_and_recorded(tmp_path, failing_controller) -> None:
    bad = failing_controller
    t = sweep.run("ch2-baseline", {"controller.kind": [f"{bad}:Bad", "baseline"]}, engines=("analytic",),
                  duration_s=0.1, out=tmp_path / "o")
    status = {r["params"]["controller.kind"]: r["status"] for r in t["rows"]}
    assert status == {f"{bad}:Bad": "failed", "baseline": "completed"}
    assert t["retried"] == 1
    failed = next(r for r in t["rows"] if r["status"] == "failed")
    assert "broken on purpose" in failed["reason"]


@pytest.mark.parametrize("fn,arg,key", [(sweep.parse_grid, ["eta"], "--grid eta"),
                                        (sweep.parse_grid, ["eta="], "--grid eta="),
                                        (sweep.parse_random, ["eta=3:1"], "--random eta=3:1"),
                                        (sweep.parse_random, ["eta=a:b"], "--random eta=a:b")])
def test_bad_sweep_input_names_it(fn, arg, key: str) -> None:
    with pytest.raises(ScenarioError, match=key.replace("[", r"\[")):
        fn(arg)


def test_unknown_key_fails_before_any_run(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="controller.etaa"):
        sweep.run("ch2-smc", {"controller.etaa": [1.0]}, engines=("analytic",), duration_s=0.1, out=tmp_path)
    assert not any((tmp_path / "runs").iterdir())


def test_sweep_command(tmp_path, capsys) -> None:
    from snake_mj.cli import main

    for bad, key in ((["--workers", "0"], "--workers 0"), (["--address", "auto"], "--address auto")):
        assert main(["sweep", "ch2-smc", "--engine", "analytic", "--out", str(tmp_path / "x"), *bad]) == 2
        assert key in capsys.readouterr().err
    with pytest.raises(SystemExit):  # argparse: not one of local, ray
        main(["sweep", "ch2-smc", "--executor", "dask"])
    assert "--executor: invalid choice: 'dask'" in capsys.readouterr().err
    assert main(["sweep", "ch2-smc", "--grid", "controller.eta=6", "--engine", "analytic", "--duration", "0.1",
                 "--out", str(tmp_path)]) == 0
    assert "1 run now, 0 skipped" in capsys.readouterr().out
    assert main(["sweep", "ch2-smc", "--grid", "controller.eta=6", "--engine", "analytic", "--duration", "0.1",
                 "--out", str(tmp_path)]) == 0
    assert "0 run now, 1 skipped" in capsys.readouterr().out


def test_sweep_figures_plot_the_tasks_own_main_metrics() -> None:
    """A snake sweep plots the snake's metrics; a side example's (no distance_m) its task's
    scalar main metrics, skipping those that are null in every run."""
    snake = [{"metrics": {"distance_m": 1.0, "mean_torque_norm_nm": 2.0}, "main_metrics": []}]
    assert sweep.figure_metrics(snake) == sweep.FIGURE_METRICS
    wmr = [{"metrics": {"final_position_error_m": 1e-3, "position_settle_time_s": None, "mean_torque_norm_nm": 0.5},
            "main_metrics": ["final_position_error_m", "position_settle_time_s", "mean_torque_norm_nm"]}]
    assert sweep.figure_metrics(wmr) == ("final_position_error_m", "mean_torque_norm_nm")
