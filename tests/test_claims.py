"""The chapter studies: claims as data, the fixed verdict rules (issue 11), the readings each claim is
also decided under and their summary (issue 27), and the study runner."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments.claims import (
    NMD,
    RESOLUTION,
    decide,
    evaluate,
    headline,
    metric_unit,
    metric_value,
    parse_claim,
    summarize,
)
from snake_mj.experiments.study import load_study, run_study, study_names
from snake_mj.scenarios import catalog_names, load

LABELS = {"A", "B"}


def _runs(a: float | None, b: float | None = 1.0, status_a: str = "completed") -> dict:
    return {"A": {"status": status_a, "reason": "x" if status_a != "completed" else "", "metrics": {"m": a}},
            "B": {"status": "completed", "metrics": {"m": b}}}


def _claim(**kw):
    base = {"id": "c", "text": "t", "book": "q", "metric": "m", "a": "A"}
    return parse_claim(base | kw, "claims[0]", LABELS)


@pytest.mark.parametrize("direction,a,verdict", [
    ("lower", 0.94, "confirmed"), ("lower", 0.96, NMD), ("lower", 1.04, NMD), ("lower", 1.2, "refuted"),
    ("higher", 1.06, "confirmed"), ("higher", 1.04, NMD), ("higher", 0.96, NMD), ("higher", 0.5, "refuted")])
def test_direction_needs_more_than_five_percent(direction: str, a: float, verdict: str) -> None:
    """Confirmed beyond +5 % in the claimed direction, refuted beyond −5 %, no measurable difference
    in between (the claims' own rule)."""
    c = _claim(rule="direction", b="B", direction=direction)
    v, measured, _ = evaluate(c, _runs(a), "analytic")
    assert v == verdict
    assert measured["relative"] == pytest.approx((1 - a) if direction == "lower" else (a - 1))


@pytest.mark.parametrize("metric,a,b,verdict", [
    ("rms_head_angle_error_rad", 3.3e-6, 3.7e-6, NMD),  # artdc-heading-better's reading (issue 32)
    ("rms_head_angle_error_rad", 3.3e-3, 3.7e-3, "confirmed"),
    ("distance_m", 2.0009, 2.0, NMD), ("distance_m", 2.0, 1.5, "refuted"),
    ("mean_torque_norm_nm", 0.0105, 0.0110, NMD)])
def test_a_difference_within_the_unit_resolution_is_no_measurable_difference(metric, a, b, verdict) -> None:
    """|a − b| within RESOLUTION of the metric's unit: no measurable difference, whatever the margin
    or the relative size (the plain comparison keeps the resolution too)."""
    runs = {"A": {"status": "completed", "metrics": {metric: a}}, "B": {"status": "completed", "metrics": {metric: b}}}
    for margin in (None, 0.0):
        kw = {} if margin is None else {"margin": margin}
        c = replace(_claim(rule="direction", b="B", direction="lower", metric=metric), **kw)
        assert evaluate(c, runs, "mujoco")[0] == verdict


def test_units_and_resolutions_cover_the_study_metrics() -> None:
    """Every metric a study compares by direction or size has a unit with a resolution."""
    from snake_mj.experiments.study import load_study, study_names

    signals = {"eta": {"unit": "1/s²"}, "eta_h": {"unit": "1/s²"}, "eta_sigma": {"unit": "1/s²"},
               "xi": {"unit": "rad/s²"}, "eps_sigma": {"unit": "1/s"}}
    for name in study_names():
        for c in load_study(name).claims:
            for x in (c, *(r.claim for r in c.readings)):
                if x.rule in ("direction", "size"):
                    for m in filter(None, (x.metric, x.b_metric)):
                        assert metric_unit(m, {"signals": signals}) in RESOLUTION, (name, c.id, m)
    assert metric_unit("mean_vt_error_mps_all") == "m/s" and metric_unit("final_cm.0") == "m"
    assert metric_unit("max_torque_norm_nm_initial") == "N m" and metric_unit("head_angle_settle_time_s") == "s"


def test_a_stalled_run_decides_no_claim() -> None:
    runs = _runs(0.5)
    runs["A"]["stalled"] = "stalled: progress 0.006 m < 0.5 m in 300 s"
    v, _, why = evaluate(_claim(rule="direction", b="B", direction="lower"), runs, "mujoco")
    assert v == "not applicable" and "run 'A': stalled: progress 0.006 m" in why


def test_the_stall_rule_reads_progress_and_the_gait() -> None:
    from snake_mj.experiments.score import stalled

    m = {"status": "completed", "duration_s": 300.0, "progress_m": 0.006, "min_vhc_norm_rad": 1.06}
    assert stalled(m) == "stalled: progress 0.006 m < 0.5 m in 300 s"
    assert stalled(m | {"progress_m": 2.0}).startswith("gait never formed: ‖h‖ ≥ 1.06 rad")
    assert stalled(m | {"progress_m": 2.0, "min_vhc_norm_rad": 0.02}) == ""
    assert stalled(m | {"status": "diverged"}) == "" and stalled({"status": "completed"}) == ""


@pytest.mark.parametrize("a,verdict", [(0.67, "confirmed"), (0.83, "confirmed"), (0.84, "refuted"),
                                       (0.51, "confirmed"), (0.50, "refuted"), (1.1, "refuted")])
def test_stated_size_within_half_to_one_and_a_half(a: float, verdict: str) -> None:
    """'about 33 % lower': the measured reduction must lie in [16.5 %, 49.5 %]."""
    c = _claim(rule="size", b="B", direction="lower", stated=0.33)
    assert evaluate(c, _runs(a), "mujoco")[0] == verdict


@pytest.mark.parametrize("rule,kw,a,verdict", [
    ("about", {"stated": 0.013}, 0.0128, "confirmed"), ("about", {"stated": 0.013}, 0.006, "refuted"),
    ("about", {"stated": -0.04}, -0.03, "confirmed"), ("about", {"stated": -0.04}, 0.03, "refuted"),
    ("ratio", {"b": "B", "stated": 1.0}, 1.4, "confirmed"), ("ratio", {"b": "B", "stated": 1.0}, 0.4, "refuted"),
    ("range", {"range": [3.0, 3.5]}, 3.1, "confirmed"), ("range", {"range": [3.0, 3.5]}, 2.9, "refuted")])
def test_value_rules(rule: str, kw: dict, a: float, verdict: str) -> None:
    assert evaluate(_claim(rule=rule, **kw), _runs(a), "analytic")[0] == verdict


def test_abs_compares_magnitudes() -> None:
    c = _claim(rule="direction", b="B", direction="lower", abs=True)
    assert evaluate(c, _runs(-0.02, -0.04), "analytic")[0] == "confirmed"
    c = _claim(rule="direction", b="B", direction="lower")
    assert evaluate(c, _runs(-0.02, -0.04), "analytic")[0] == "refuted"


@pytest.mark.parametrize("runs,why", [(_runs(0.5, status_a="diverged"), "diverged"),
                                      (_runs(0.5, status_a="unavailable"), "unavailable"),
                                      (_runs(None), "null"), ({"B": _runs(1.0)["B"]}, "not run")])
def test_not_applicable_says_why(runs: dict, why: str) -> None:
    v, _, reason = evaluate(_claim(rule="direction", b="B", direction="lower"), runs, "analytic")
    assert v == "not applicable" and why in reason


def test_engine_restricted_claim() -> None:
    c = _claim(rule="range", range=[0, 1], engines=["analytic"])
    assert evaluate(c, _runs(0.5), "mujoco")[0] == "not applicable"
    assert evaluate(c, _runs(0.5), "analytic")[0] == "confirmed"


def test_metric_paths() -> None:
    m = {"final_cm": [3.1, -1.1], "x": None, "y": float("nan"), "z": 2}
    assert metric_value(m, "final_cm.1") == -1.1 and metric_value(m, "z") == 2.0
    assert metric_value(m, "x") is None and metric_value(m, "y") is None and metric_value(m, "nope") is None


@pytest.mark.parametrize("bad,key", [({"rule": "bigger"}, "claims[0].rule"), ({"rule": "direction"}, "claims[0].b"),
                                     ({"rule": "range", "range": [2, 1]}, "claims[0].range"),
                                     ({"rule": "about", "stated": 0}, "claims[0].stated"),
                                     ({"rule": "about", "stated": 1, "colour": 1}, "claims[0].colour"),
                                     ({"rule": "ratio", "b": "Z", "stated": 1}, "claims[0].b"),
                                     ({"rule": "direction", "b": "B", "direction": "up"}, "claims[0].direction")])
def test_bad_claims_name_the_key(bad: dict, key: str) -> None:
    with pytest.raises(ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
        _claim(**bad)


def _runs_m(**metrics: dict) -> dict:
    """Completed runs by label with the given metrics."""
    return {label: {"status": "completed", "metrics": m} for label, m in metrics.items()}


def test_a_reading_that_flips_the_verdict_is_named() -> None:
    """10 % worse: refuted; the whole-run reading confirms (it flips the verdict), the plain comparison
    agrees: `depends on reading (whole run)`. A 3 % difference shows no measurable difference, and
    stays so whatever its readings say: noise is never a reading."""
    c = _claim(rule="direction", b="B", direction="lower", metric="m",
               readings=[{"name": "whole run", "metric": "m_all"}, {"name": "plain comparison", "margin": 0.0}])
    runs = _runs_m(A={"m": 1.1, "m_all": 0.5}, B={"m": 1.0, "m_all": 1.0})
    d = decide(c, runs, "analytic")
    assert d["verdict"] == "refuted"
    assert {n: r["verdict"] for n, r in d["readings"].items()} == {"whole run": "confirmed",
                                                                    "plain comparison": "refuted"}
    assert d["outcome"] == "depends on reading" and d["flipped_by"] == ["whole run"]
    assert d["summary"] == "depends on reading (whole run)"
    runs["A"]["metrics"]["m_all"] = 1.03  # the whole run within the margin: it contradicts nothing
    d = decide(c, runs, "analytic")
    assert d["readings"]["whole run"]["verdict"] == NMD and d["summary"] == "robust" and d["outcome"] == "refuted"
    runs["A"]["metrics"]["m"] = 0.97  # the claim's own comparison within the margin
    d = decide(c, runs, "analytic")
    assert d["verdict"] == NMD and d["outcome"] == NMD and d["readings"]["plain comparison"]["verdict"] == "confirmed"
    assert d["flipped_by"] == [] and "within the 5% margin" in d["reason"]


def test_a_claim_that_holds_under_every_reading_is_robust() -> None:
    c = _claim(rule="ratio", b="B", stated=1.0, readings=[{"name": "same order of magnitude", "band": [0.1, 10.0]},
                                                          {"name": "other run", "a": "B"}])
    d = decide(c, _runs(1.2), "mujoco")
    assert d["verdict"] == "confirmed" and d["summary"] == "robust" and d["outcome"] == "confirmed"
    assert d["readings"]["same order of magnitude"]["measured"]["ratio"] == pytest.approx(1.2)
    assert summarize("refuted", {}) == {"summary": "no other reading", "flipped_by": [], "outcome": "refuted"}
    # an undecided reading flips nothing; an undecided claim is not applicable whatever its readings say
    assert summarize("confirmed", {"x": "not applicable"})["outcome"] == "confirmed"
    assert summarize("not applicable", {"x": "confirmed"})["outcome"] == "not applicable"
    assert headline(["confirmed", "depends on reading", "confirmed", NMD]) == {
        "confirmed": 2, "refuted": 0, NMD: 1, "depends on reading": 1, "not applicable": 0}


def test_a_run_against_itself_and_a_reading_with_another_rule() -> None:
    """b_metric reads another metric on b (a settled value against the same run's initial one); a
    reading may change the rule, dropping the keys the new rule does not use."""
    c = _claim(rule="direction", b="A", b_metric="m0", direction="lower", metric="m",
               readings=[{"name": "bound", "rule": "range", "range": [0.0, 0.5]}])
    d = decide(c, _runs_m(A={"m": 0.4, "m0": 2.0}), "analytic")
    assert d["verdict"] == "confirmed" and d["measured"]["relative"] == pytest.approx(0.8)
    assert set(d["measured"]) == {"A: m", "A: m0", "relative"}
    assert c.readings[0].claim.rule_dict() == {"rule": "range", "metric": "m", "a": "A", "range": [0.0, 0.5]}
    assert d["summary"] == "robust"


@pytest.mark.parametrize("reading,key", [({"name": "r", "window": "all"}, "claims[0].readings[0].window"),
                                         ({"metric": "m_all"}, "claims[0].readings[0].name"),
                                         ({"name": "r"}, "claims[0].readings[0]"),
                                         ({"name": "r", "band": [0.1, 10]}, "claims[0].readings[0].band"),
                                         ({"name": "r", "margin": -0.1}, "claims[0].readings[0].margin"),
                                         ({"name": "r", "a": "Z"}, "claims[0].readings[0].a")])
def test_bad_readings_name_the_key(reading: dict, key: str) -> None:
    with pytest.raises(ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
        _claim(rule="direction", b="B", direction="lower", readings=[reading])


def test_the_claims_own_rule_stays_the_fixed_one() -> None:
    with pytest.raises(ScenarioError, match=r"claims\[0\]\.margin: only a reading"):
        _claim(rule="direction", b="B", direction="lower", margin=0.0)
    with pytest.raises(ScenarioError, match="unique"):
        _claim(rule="range", range=[0, 1], readings=[{"name": "r", "range": [0, 2]}, {"name": "r", "range": [0, 3]}])


def test_shipped_studies_parse_and_name_catalog_scenarios() -> None:
    assert {"ch1", "ch2", "ch3", "ch4", "ch5", "ch5-wmr", "ch6", "ch6-native", "kappa"} <= set(study_names())
    for name in study_names():
        st = load_study(name)
        for r in st.runs:
            assert r.scenario in catalog_names()
            load(r.scenario, r.overrides)  # the overrides are valid keys
        if name.startswith("ch"):
            assert st.claims, name


def test_study_runs_decide_claims_and_keep_failures(tmp_path) -> None:
    """A short ch4-like study on the analytic engine: claims.json has the issue's shape, a run that
    fails (bad override) is recorded with its reason, the others complete, a run the engine cannot
    do is marked unavailable and its claims are not applicable. 8 s: long enough for TDC and ARTDC
    to form the gait and make the progress of the stall rule (measured: ‖h‖ down to 1e-3 rad,
    33 mm of progress against the 13 mm asked in 8 s)."""
    study_file = tmp_path / "mini.toml"
    study_file.write_text('''
title = "mini"
[[runs]]
label = "TDC"
scenario = "ch4-tdc"
[[runs]]
label = "ARTDC"
scenario = "ch4-artdc"
[[runs]]
label = "broken"
scenario = "ch4-tdc"
set = ["controller.K=-1"]
[[runs]]
label = "WMR"
scenario = "ex-wmr-circle"
set = ['engines=["mujoco"]']
[[claims]]
id = "vhc"
text = "ARTDC keeps the VHC error smaller than TDC"
book = "§4.3.1"
rule = "direction"
metric = "rms_vhc_norm_rad"
a = "ARTDC"
b = "TDC"
direction = "lower"
readings = [{ name = "whole run", metric = "rms_vhc_norm_rad_all" }, { name = "plain comparison", margin = 0.0 }]
[[claims]]
id = "faster-initial"
text = "a claim the project asks"
book = "none"
origin = "project"
rule = "direction"
metric = "max_torque_norm_nm_initial"
a = "ARTDC"
b = "TDC"
direction = "higher"
[[claims]]
id = "flat"
text = "needs the WMR"
book = "§5.2"
rule = "ratio"
metric = "mean_torque_norm_nm"
a = "WMR"
b = "TDC"
stated = 1.0
''')
    res = run_study(load_study(str(study_file)), ("analytic",), 8.0, tmp_path / "out")
    status = {r["label"]: r["status"] for r in res["runs"]}
    assert status == {"TDC": "completed", "ARTDC": "completed", "broken": "failed", "WMR": "unavailable"}
    broken = next(r for r in res["runs"] if r["label"] == "broken")
    assert "controller.K" in broken["reason"]
    on_disk = json.loads((tmp_path / "out" / "claims.json").read_text())
    assert on_disk["chapter"] == "mini"
    c = {x["id"]: x for x in on_disk["claims"]}
    assert set(c["vhc"]) >= {"id", "text", "book", "measured", "verdict"}
    assert c["vhc"]["verdict"]["analytic"] in ("confirmed", "refuted", NMD)
    assert {r["label"]: r["stalled"] for r in on_disk["runs"] if r["status"] == "completed"} == {"TDC": "", "ARTDC": ""}
    assert set(c["vhc"]["measured"]["analytic"]) == {"ARTDC", "TDC", "relative"}
    assert (
        c["flat"]["verdict"]["analytic"] == "not applicable"
        and "no 'analytic' engine" in c["flat"]["reason"]["analytic"]
    )
    assert (tmp_path / "out" / "analytic" / "figures" / "vhc_norm.png").exists()
    # each reading's verdict and the summary, per engine; the headline counts the book's claims
    assert on_disk["format"] == 2 and [r["name"] for r in c["vhc"]["readings"]] == ["whole run", "plain comparison"]
    whole = c["vhc"]["readings"][0]
    assert whole["verdict"]["analytic"] in ("confirmed", "refuted", NMD)
    assert "rms_vhc_norm_rad_all" in whole["rule_text"]
    own = c["vhc"]["verdict"]["analytic"]
    decided = {r["name"]: r["verdict"]["analytic"] for r in c["vhc"]["readings"]}
    flips = [] if own == NMD else [n for n, v in decided.items() if v in ("confirmed", "refuted") and v != own]
    assert c["vhc"]["flipped_by"]["analytic"] == flips
    assert c["vhc"]["summary"]["analytic"] == (f"depends on reading ({', '.join(flips)})" if flips
                                               else NMD if own == NMD else "robust")
    assert c["flat"]["outcome"]["analytic"] == "not applicable" and c["faster-initial"]["origin"] == "project"
    assert (
        sum(on_disk["headline"]["analytic"].values()) == 2
        and sum(on_disk["headline_project"]["analytic"].values()) == 1
    )
    assert on_disk["headline"]["analytic"]["not applicable"] == 1
    tdc = next(r for r in on_disk["runs"] if r["label"] == "TDC")
    assert "max_torque_norm_nm_initial" in tdc["metrics"] and "rms_vhc_norm_rad_all" in tdc["metrics"]
    md = (tmp_path / "out" / "claims.md").read_text()
    assert "| `vhc`" in md and "## Headline" in md and "| `vhc` | whole run |" in md
    assert "the project's question, not the book's" in md


def test_a_variant_keeps_the_plant_of_a_reference_run() -> None:
    """ch6-native adds MuJoCo's friction cone to every channel run, not to the flat-ground C1."""
    runs = {r.label: r for r in load_study("ch6-native").runs}
    assert runs["C8"].overrides[-1] == "mujoco.wall_friction='native'"
    assert runs["C1 flat ground"].keep_plant and runs["C1 flat ground"].overrides == ()


def test_the_claims_metrics_growth_reversals_and_first_reach() -> None:
    from snake_mj.stats import first_time_below, growth_ratio, reversals_per_pass

    t = np.linspace(0.0, 10.0, 1001)
    assert growth_ratio(t, np.sin(t)) == pytest.approx(1.0, abs=1e-3)  # a bounded oscillation
    assert growth_ratio(t, t * np.sin(3 * t)) > 1.5  # one that keeps growing
    assert growth_ratio(t, np.exp(-t)) < 0.01 and growth_ratio(t[:1], t[:1]) is None
    assert first_time_below(t, np.exp(-t), 0.1) == pytest.approx(2.31, abs=0.01)
    assert first_time_below(t, np.ones_like(t), 0.1) is None
    sweep = 0.075 + 0.05 * np.sin(2 * np.pi * t)  # wall to wall, ten cycles: 20 passes, 20 reversals
    assert reversals_per_pass(sweep, 0.075, 0.001) == pytest.approx(1.0, abs=0.06)
    bounce = sweep + 0.004 * np.sin(2 * np.pi * 8 * t) * (np.abs(sweep - 0.075) > 0.04)  # turns back at each wall
    assert reversals_per_pass(bounce, 0.075, 0.001) > 1.5
    assert reversals_per_pass(np.full(50, 0.02), 0.075, 0.001) is None  # never passes the centre


@pytest.mark.parametrize("argv,msg", [(["study", "ch9"], "no such study"),
                                      (["study", "kappa", "--engine", "analytic"], "--engine analytic"),
                                      (["study", "ch3", "--duration", "-1"], "--duration"),
                                      (["study", "ch3", "--jobs", "0"], "--jobs")])
def test_study_command_bad_input_exits_2(argv: list[str], msg: str, capsys) -> None:
    from snake_mj.cli import main

    assert main(argv) == 2
    assert msg in capsys.readouterr().err


def test_study_command_writes_claims(tmp_path, capsys) -> None:
    from snake_mj.cli import main

    assert main(["study", "ch3", "--engine", "analytic", "--duration", "0.2", "--no-rrd", "--out",
                 str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "tdc-farther" in out and (tmp_path / "claims.json").exists()
    res = json.loads((tmp_path / "claims.json").read_text())
    assert res["engines"] == ["analytic"] and all("analytic" in c["verdict"] for c in res["claims"])
