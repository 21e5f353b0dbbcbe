"""``snake-mj tune`` (Optuna), the controllers' search spaces, and the gains a run or a board uses."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from snake_mj import build, cli
from snake_mj.errors import ScenarioError
from snake_mj.experiments import leaderboard
from snake_mj.experiments.search_space import resolve
from snake_mj.scenarios import gains, load
from snake_mj.tunable import Tunable

try:
    import optuna
except ImportError:  # the tune extra (pip install -e '.[tune]'; scripts/setup.sh installs it)
    optuna = None
needs_optuna = pytest.mark.skipif(optuna is None, reason="Optuna (the tune extra) is not installed")
ROOT = Path(__file__).resolve().parent.parent
TUNE = ["tune", "planar-track-v2", "--controller", "baseline", "--engine", "analytic"]


def _space(scenario: str, kind: str, user: dict | None = None, factor: float = 10.0):
    sc = load(scenario, [f"controller.kind={kind!r}"])
    cls = build.controller_class(kind)
    values = {k: v for k, v in sc["controller"].items() if k != "kind"}
    return resolve(cls, build.make_context(sc), values, user, factor)


def test_default_space_is_the_book_gain_times_or_over_ten_and_stability_bounds_win() -> None:
    c1 = _space("ch5-baseline", "baseline")
    assert (c1["KP"].lo, c1["KP"].hi, c1["KP"].log) == pytest.approx((1.0, 100.0, True)) and c1["KP"].book == 10.0
    tdc = _space("ch3-tdc", "tdc")
    # (3.9) at the straight posture: Mbar < 2/λmax(M_h⁻¹) ≈ 8.5e-4, tighter than 5e-4 × 10
    assert tdc["Mbar"].lo == pytest.approx(5e-5) and tdc["Mbar"].hi == pytest.approx(8.526e-4, rel=1e-3)
    assert "3.9" in tdc["Mbar"].source
    gait = _space("gait", "gait")  # kd_t·Te·λmax < 2: kd_t < 0.853 instead of 0.5 × 10
    assert gait["kd_t"].hi == pytest.approx(0.8526, rel=1e-3) and "sampled-data" in gait["kd_t"].source
    user = _space("ch3-tdc", "tdc", {"Mbar": Tunable(1e-4, 1e-2, True)})  # the user's bounds are taken as given
    assert (user["Mbar"].hi, user["Mbar"].source) == (1e-2, "--space")
    wide = _space("ch3-tdc", "tdc", factor=100.0)  # --factor widens the default box, the stability bound stays
    assert wide["KP"].hi == pytest.approx(1000.0) and wide["Mbar"].hi == tdc["Mbar"].hi
    with pytest.raises(ScenarioError, match="--factor"):
        _space("ch3-tdc", "tdc", factor=1.0)


@pytest.mark.parametrize("item,words", [("NOPE=1:2", ["--space NOPE", "not a key"]),
                                        ("KP=5:1", ["--space KP", "lo = 5 >= hi = 1"]),
                                        ("KD=0:10:log", ["--space KD", "log scale"])])
def test_a_bad_space_is_exit_2_naming_the_key(item: str, words: list[str], tmp_path, capsys) -> None:
    assert cli.main([*TUNE, "--space", item, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words) and "Traceback" not in err
    assert not (tmp_path / "study.db").exists()  # refused before the study is made


@needs_optuna
def test_a_trial_that_breaks_a_stability_condition_is_a_recorded_failure(tmp_path) -> None:
    out = tmp_path / "t"
    args = ["tune", "planar-track-v2", "--controller", "tdc", "--engine", "analytic", "--trials", "2", "--seeds", "1",
            "--duration", "0.2", "--space", "Mbar=1e-3:2e-3", "--out", str(out), "--quiet"]
    assert cli.main(args) == 0
    res = json.loads((out / "tune.json").read_text())
    assert [t["value"] for t in res["trials"]] == [0.0, 0.0]
    assert all("eq. 3.9 broken" in t["failure"] and t["seeds"] == {} for t in res["trials"])  # not run
    assert res["space"]["Mbar"]["source"] == "--space"


@needs_optuna
def test_the_pruner_stops_a_trial_clearly_worse_after_its_first_seed() -> None:
    from snake_mj.experiments.tune import _make_pruner

    study = optuna.create_study(direction="maximize", pruner=_make_pruner(optuna))
    dist = {"x": optuna.distributions.FloatDistribution(0.0, 1.0)}
    for v in (0.5, 0.6, 0.7, 0.8, 0.9):  # five finished trials, their first seed's running mean at step 0
        study.add_trial(optuna.trial.create_trial(params={"x": v}, distributions=dist, value=v,
                                                  intermediate_values={0: v, 1: v}))

    def first_seed(v: float) -> bool:
        t = study.ask()
        t.report(v, 0)
        pruned = t.should_prune()
        study.tell(t, state=optuna.trial.TrialState.PRUNED if pruned else optuna.trial.TrialState.FAIL)
        return pruned

    assert first_seed(0.55)  # below the lower quartile (0.6) of the finished trials at that seed
    assert first_seed(0.0)  # its first seed failed where the finished ones scored
    assert not first_seed(0.65) and not first_seed(0.95)


def _study(out: Path):
    return optuna.load_study(study_name="planar-track-v2-baseline-analytic", storage=f"sqlite:///{out / 'study.db'}")


def _kill_mid_trial(out: Path) -> None:
    """Start a 3-trial study in a subprocess and SIGKILL it while trial 1 runs (its parameters drawn,
    its runs started), so that the storage holds a RUNNING trial of a dead driver."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "snake_mj", *TUNE, "--trials", "3", "--seeds", "2", "--duration", "2",
           "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    query = ("SELECT t.number FROM trials t JOIN trial_user_attributes a ON a.trial_id = t.trial_id "
             "WHERE t.state = 'RUNNING' AND t.number = 1 AND a.key = 'derived'")
    deadline = time.monotonic() + 240
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "study.db").exists():
                try:
                    with sqlite3.connect(out / "study.db", timeout=0.2) as db:
                        if db.execute(query).fetchall():
                            proc.send_signal(signal.SIGKILL)
                            break
                except sqlite3.OperationalError:  # the tables are not there yet, or the file is locked
                    pass
            time.sleep(0.01)
    finally:
        if proc.poll() is None and time.monotonic() >= deadline:
            proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()[-2000:]


@needs_optuna
def test_a_study_resumes_after_a_kill_and_repeats_with_its_seed(tmp_path) -> None:
    for attempt in range(3):  # the kill races the trial's end: try again in the rare case it lost
        a = tmp_path / f"a{attempt}"
        _kill_mid_trial(a)
        before = {t.number: t for t in _study(a).get_trials()}
        if before.get(1) is not None and before[1].state.name == "RUNNING":
            break
    else:
        pytest.fail("the subprocess was never killed while trial 1 ran")
    assert before[0].state.name == "COMPLETE"
    assert cli.main([*TUNE, "--trials", "3", "--seeds", "2", "--duration", "2", "--out", str(a), "--quiet"]) == 0
    after = _study(a).get_trials()
    by_number = {t.number: t for t in after}
    assert by_number[0].params == before[0].params and by_number[0].value == before[0].value  # finished: kept
    assert by_number[1].state.name == "FAIL"  # the unfinished trial, run again with the same params
    redo = [t for t in after if t.system_attrs.get("failed_trial") == 1]
    assert len(redo) == 1 and redo[0].state.name in ("COMPLETE", "PRUNED") and redo[0].params == before[1].params
    finished = [t for t in after if t.state.name in ("COMPLETE", "PRUNED")]
    assert len(finished) == 3 and all(len(t.user_attrs["seeds"]) == 2 for t in finished)
    assert set(finished[0].user_attrs["seeds"]) == {"1000", "1001"}  # the tuning seeds, not the board's

    b = tmp_path / "b"  # the same seed, uninterrupted: the same trials in the same order
    assert cli.main([*TUNE, "--trials", "3", "--seeds", "2", "--duration", "2", "--out", str(b), "--quiet"]) == 0
    assert [t.params for t in finished] == [t.params for t in _study(b).get_trials()]
    assert finished[0].user_attrs.get("book") and finished[0].params["KP"] == 10.0  # trial 0: the book's gains
    res = json.loads((b / "tune.json").read_text())
    assert res["budget"]["trials"] == 3 and res["tuning_seeds"] == [1000, 1001] and len(res["trials"]) == 3
    assert (b / "optimization_history.png").is_file() and res["provenance"]["snake_mj"]
    text = (b / "baseline-analytic.toml").read_text()
    assert "3 trials x 2 seeds (1000..1001) x 2 s" in text and "commit" in text
    assert gains.read(b / "baseline-analytic.toml", "baseline") == {**res["best"]["params"], **res["best"]["derived"]}
    with pytest.raises(ScenarioError, match="other settings"):  # a resumed study must keep its settings
        from snake_mj.experiments.tune import TuneSettings, run

        run(TuneSettings("planar-track-v2", "baseline", "analytic", 3, 2, 3.0, out=b))


def test_gains_file_with_an_unknown_key_is_an_error_naming_it(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[controller]\nKP = 100.0\nNOPE = 1.0\n")
    assert cli.main(["run", "ch5-baseline", "--engine", "analytic", "--duration", "0.1", "--gains", str(bad),
                     "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: controller.NOPE" in err and "unknown key" in err
    good = tmp_path / "good.toml"
    good.write_text("[controller]\nkind = \"baseline\"\nKP = 100.0\n")
    out = tmp_path / "ok"
    assert cli.main(["run", "ch5-baseline", "--engine", "analytic", "--duration", "0.1", "--gains", str(good),
                     "--out", str(out), "--quiet", "--no-rrd"]) == 0
    assert load(str(out / "scenario.toml"))["controller"]["KP"] == 100.0
    assert cli.main(["run", "ch5-baseline", "--gains", "tuned"]) == 2  # a scenario is not a task: --task needed
    assert "--task" in capsys.readouterr().err


def test_gains_both_gives_two_labelled_rows_and_seed_start_moves_the_seeds(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(gains, "tuned_dir", lambda: tmp_path / "tuned")
    with pytest.raises(ScenarioError, match="no tuned gains"):  # before any run
        leaderboard.run(["planar-track-v2"], ["baseline"], 1, ("analytic",), 0.3, tmp_path / "none", gains="tuned")
    gains.write(gains.tuned_path("planar-track-v2", "baseline", "analytic"), "baseline", {"KP": 50.0, "KD": 5.0},
                ["test gains"])
    res = leaderboard.run(["planar-track-v2"], ["baseline"], 2, ("analytic",), 0.3, tmp_path / "o", gains="both",
                          seed_start=5)
    assert sorted(r["controller"] for r in res["rows"]) == ["C1 [book]", "C1 [tuned]"]
    assert {r["seed"] for r in res["runs"]} == {5, 6} and res["seed_start"] == 5
    tuned = next(r for r in res["runs"] if r["controller"] == "C1 [tuned]")
    assert load(str(Path(tuned["dir"]) / "scenario.toml"))["controller"]["KP"] == 50.0
    book = next(r for r in res["runs"] if r["controller"] == "C1 [book]" and r["seed"] == tuned["seed"])
    assert load(str(Path(book["dir"]) / "scenario.toml"))["controller"]["KP"] == 10.0
    one = tmp_path / "one"  # a scenario takes a task's tuned gains when the task is named
    assert cli.main(["run", "ch5-baseline", "--engine", "analytic", "--duration", "0.1", "--gains", "tuned", "--task",
                     "planar-track-v2", "--out", str(one), "--quiet", "--no-rrd"]) == 0
    assert load(str(one / "scenario.toml"))["controller"]["KD"] == 5.0
    assert not (Path(book["dir"]) / "figures").exists()  # bulk runs skip the per-run figures ...
    assert cli.main(["figures", book["dir"]]) == 0  # ... and render them on demand
    assert (Path(book["dir"]) / "figures" / "cm_path.png").is_file()


@needs_optuna
def test_the_book_then_the_hand_tune_are_enqueued_and_each_study_starts_from_its_own_sobol_points(
        tmp_path, monkeypatch) -> None:
    """Trial 0 is the book's gains, trial 1 the documented hand-tune (with the book's value for a
    searched key it does not set); the sampled trials after them are scrambled Sobol points seeded
    by the study's name, so two studies of one controller start from different points."""
    from snake_mj.experiments import tune

    hand = tmp_path / "hand.toml"
    gains.write(hand, "baseline", {"KP": 50.0, "KD": 20.0}, ["a test's hand-tune"])
    monkeypatch.setattr(gains, "hand_path", lambda task, kind, engine: hand)
    out = tmp_path / "t"
    assert cli.main([*TUNE, "--trials", "4", "--seeds", "1", "--duration", "0.2", "--out", str(out), "--quiet"]) == 0
    trials = json.loads((out / "tune.json").read_text())["trials"]
    book = {k: v for k, v in load("ch5-baseline")["controller"].items() if k != "kind"}
    assert trials[0]["params"] == {k: pytest.approx(book[k]) for k in trials[0]["params"]}
    assert trials[1]["params"]["KP"] == 50.0 and trials[1]["params"]["KD"] == 20.0
    assert trials[1]["params"]["Kz"] == pytest.approx(book["Kz"])
    assert "Sobol" in json.loads((out / "tune.json").read_text())["sampler"]
    a = tune._sampler(optuna, 0, "planar-track-v2-baseline-analytic", 0, 0)
    b = tune._sampler(optuna, 0, "planar-uncertain-v2-baseline-analytic", 0, 0)
    assert isinstance(a, optuna.samplers.QMCSampler) and a._seed != b._seed
    assert isinstance(tune._sampler(optuna, 0, "x", tune.STARTUP_TRIALS, 20), optuna.samplers.TPESampler)
