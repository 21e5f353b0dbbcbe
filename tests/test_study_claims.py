"""The chapter studies' claims under their readings (issue 27), at the study level: claims.json's
format 2 and its headline counts, claims.md, on synthetic runs whose verdicts are known by
construction; every shipped study's claims naming metrics its runs produce; and the side
examples' studies (ch1, ch5-wmr) end to end on both engines."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from snake_mj.experiments.claims import OUTCOMES, VERDICTS
from snake_mj.experiments.study import (
    CLAIMS_FORMAT,
    TABLE_KEYS,
    _claims_json,
    claims_markdown,
    load_study,
    run_study,
    study_names,
)

STUDY = '''
title = "synthetic"
book = "Fig. 0.1"
[[runs]]
label = "A"
scenario = "ch2-smc"
[[runs]]
label = "B"
scenario = "ch2-baseline"
[[runs]]
label = "C"
scenario = "ch2-asmc"

[[claims]]
id = "far"
text = "A travels farther than B"
book = "q1"
rule = "direction"
metric = "distance_m"
a = "A"
b = "B"
direction = "higher"
readings = [{ name = "path length", metric = "path_length_m", note = "along the path" },
            { name = "plain comparison", margin = 0.0 }]

[[claims]]
id = "similar"
text = "A's torque is similar to B's"
book = "q2"
rule = "ratio"
metric = "mean_torque_norm_nm"
a = "A"
b = "B"
stated = 1.0
readings = [{ name = "same order of magnitude", band = [0.1, 10.0] },
            { name = "whole run", metric = "mean_torque_norm_nm_all" }]

[[claims]]
id = "lighter"
text = "A needs less torque than B"
book = "q3"
rule = "direction"
metric = "mean_torque_norm_nm"
a = "A"
b = "B"
direction = "lower"
readings = [{ name = "whole run", metric = "mean_torque_norm_nm_all" }]

[[claims]]
id = "bounded"
text = "C's gain stays bounded"
book = "q4"
rule = "range"
metric = "growth_eta"
a = "C"
range = [0.0, 1.5]

[[claims]]
id = "own"
origin = "project"
text = "A travels farther than B (the project's question)"
book = "none"
rule = "direction"
metric = "distance_m"
a = "A"
b = "B"
direction = "higher"
'''

# (engine, label) → metrics. analytic: A 10 % less far than B in displacement, twice as far along the
# path; A's torque 3 × B's; C's gain grows by 1.2. mujoco: A 50 % farther on both, torque 1.2 × B's;
# C diverged.
METRICS = {
    ("analytic", "A"): {"distance_m": 0.9, "path_length_m": 2.0, "mean_torque_norm_nm": 3.0,
                        "mean_torque_norm_nm_all": 3.0},
    ("analytic", "B"): {"distance_m": 1.0, "path_length_m": 1.0, "mean_torque_norm_nm": 1.0,
                        "mean_torque_norm_nm_all": 1.0},
    ("analytic", "C"): {"growth_eta": 1.2},
    ("mujoco", "A"): {"distance_m": 1.5, "path_length_m": 1.5, "mean_torque_norm_nm": 1.2,
                      "mean_torque_norm_nm_all": 1.2},
    ("mujoco", "B"): {"distance_m": 1.0, "path_length_m": 1.0, "mean_torque_norm_nm": 1.0,
                      "mean_torque_norm_nm_all": 1.0},
    ("mujoco", "C"): {},
}


@pytest.fixture
def synthetic(tmp_path: Path) -> dict:
    """claims.json (as a dict) of the synthetic study on the runs of :data:`METRICS`."""
    path = tmp_path / "synthetic.toml"
    path.write_text(STUDY)
    rows = [{"label": label, "scenario": "x", "set": [], "engine": e, "dir": str(tmp_path / f"{label}-{e}"),
             "status": "diverged" if not m else "completed", "reason": "NaN at t = 1 s" if not m else "",
             "metrics": m} for (e, label), m in METRICS.items()]
    return _claims_json(load_study(str(path)), ("analytic", "mujoco"), rows, None, 1.0)


def test_each_reading_decided_and_the_flipping_ones_named(synthetic: dict) -> None:
    c = {x["id"]: x for x in synthetic["claims"]}
    far = c["far"]
    assert [r["name"] for r in far["readings"]] == ["path length", "plain comparison"]
    assert far["verdict"] == {"analytic": "refuted", "mujoco": "confirmed"}  # 10 % the other way
    assert [r["verdict"]["analytic"] for r in far["readings"]] == ["confirmed", "refuted"]
    assert far["readings"][0]["measured"]["analytic"] == {"A": 2.0, "B": 1.0, "relative": 1.0}
    assert far["summary"]["analytic"] == "depends on reading (path length)"
    assert far["flipped_by"] == {"analytic": ["path length"], "mujoco": []}
    assert far["outcome"] == {"analytic": "depends on reading", "mujoco": "confirmed"}
    assert far["summary"]["mujoco"] == "robust"
    assert "(plain comparison)" in far["readings"][1]["rule_text"] and far["readings"][1]["rule"]["margin"] == 0.0
    # a ratio of 3: refuted by ½-1½, confirmed as the same order of magnitude, refuted on the whole run
    sim = c["similar"]
    assert sim["verdict"]["analytic"] == "refuted" and sim["flipped_by"]["analytic"] == ["same order of magnitude"]
    assert [r["verdict"]["analytic"] for r in sim["readings"]] == ["confirmed", "refuted"]
    assert sim["readings"][0]["rule"]["band"] == [0.1, 10.0] and sim["outcome"]["mujoco"] == "confirmed"
    assert c["lighter"]["outcome"] == {"analytic": "refuted", "mujoco": "refuted"}
    assert c["lighter"]["summary"] == {"analytic": "robust", "mujoco": "robust"}
    bounded = c["bounded"]
    assert bounded["summary"]["analytic"] == "no other reading" and bounded["outcome"]["analytic"] == "confirmed"
    assert bounded["outcome"]["mujoco"] == "not applicable" and "diverged" in bounded["reason"]["mujoco"]


def test_format_2_and_the_headline_counts(synthetic: dict) -> None:
    """The book's claims counted per outcome and engine; the project's question apart."""
    assert synthetic["format"] == CLAIMS_FORMAT == 2
    nmd = "no measurable difference"
    assert synthetic["headline"] == {
        "analytic": {"confirmed": 1, "refuted": 1, nmd: 0, "depends on reading": 2, "not applicable": 0},
        "mujoco": {"confirmed": 2, "refuted": 1, nmd: 0, "depends on reading": 0, "not applicable": 1}}
    assert synthetic["headline_project"] == {
        "analytic": {"confirmed": 0, "refuted": 1, nmd: 0, "depends on reading": 0, "not applicable": 0},
        "mujoco": {"confirmed": 1, "refuted": 0, nmd: 0, "depends on reading": 0, "not applicable": 0}}
    claim_keys = {"id", "text", "book", "origin", "reading", "rule", "rule_text", "measured", "verdict", "reason",
                  "readings", "summary", "flipped_by", "outcome"}
    assert all(set(c) == claim_keys for c in synthetic["claims"])
    assert {"name", "note", "rule", "rule_text", "measured", "verdict", "reason"} == set(
        synthetic["claims"][0]["readings"][0])
    assert synthetic["table"] == [list(k) for k in TABLE_KEYS]  # no task declared its own: the snake's columns
    a = next(r for r in synthetic["runs"] if r["label"] == "A" and r["engine"] == "analytic")
    assert a["metrics"]["path_length_m"] == 2.0  # a metric only a reading names is kept with the run


def test_claims_md_shows_the_headline_summaries_and_readings(synthetic: dict) -> None:
    md = claims_markdown(synthetic)
    assert md.index("## Headline") < md.index("## Runs on analytic") < md.index("## Claims")
    assert "| engine | " + " | ".join(OUTCOMES) + " |" in md
    assert "| analytic | 1 | 1 | 0 | 2 | 0 |" in md and "| mujoco | 2 | 1 | 0 | 0 | 1 |" in md
    assert "| analytic, the project's own questions | 0 | 1 | 0 | 0 | 0 |" in md
    far = next(line for line in md.splitlines() if line.startswith("| `far`: "))
    assert "**refuted** | depends on reading (path length) |" in far
    assert "**confirmed** | robust |" in far
    reading = next(line for line in md.splitlines() if line.startswith("| `far` | path length: along the path |"))
    assert "**confirmed** (A 2, B 1, relative 1)" in reading
    own = next(line for line in md.splitlines() if line.startswith("| `own`: "))
    assert "(the project's question, not the book's)" in own
    assert "- `far`: q1" in md


def _produced_metrics() -> dict[tuple[str, str], dict]:
    """metrics.json of every distinct (scenario, controller) any shipped study runs: 0.05 s on the
    analytic engine (or the scenario's only engine)."""
    from snake_mj import api
    from snake_mj.outputs import metrics
    from snake_mj.scenarios import load

    out: dict[tuple[str, str], dict] = {}
    for name in study_names():
        for r in load_study(name).runs:
            sc = load(r.scenario, [*r.overrides, "duration_s=0.05"])  # the overrides validate
            key = (sc.name, sc.controller_kind)
            if key not in out:
                res = api.simulate(sc, "analytic" if "analytic" in sc.engines else sc.engines[0])
                assert res.status == "completed", (name, r.label, res.reason)
                out[key] = metrics.compute(res)
    return out


def test_every_claim_and_reading_names_a_metric_its_runs_produce() -> None:
    """A misspelt metric would leave a claim `not applicable` (null) on every engine for ever."""
    from snake_mj.scenarios import load

    produced = _produced_metrics()
    checked = 0
    for name in study_names():
        st = load_study(name)
        runs = {}
        for r in st.runs:
            sc = load(r.scenario, list(r.overrides))
            runs[r.label] = produced[(sc.name, sc.controller_kind)]
        for c in st.claims:
            for x in (c, *(rd.claim for rd in c.readings)):
                for label, metric in ((x.a, x.metric), (x.b, x.b_metric or x.metric)):
                    if label is not None:
                        assert metric.partition(".")[0] in runs[label], (name, c.id, label, metric)
                        checked += 1
    assert checked > 200  # every chapter's claims and readings were looked at


def test_double_pendulum_study_end_to_end_on_both_engines(tmp_path: Path, capsys) -> None:
    from snake_mj.cli import main

    assert main(["study", "ch1", "--engine", "both", "--duration", "1", "--no-rrd", "--out", str(tmp_path)]) == 0
    assert "## Headline" in capsys.readouterr().out
    _check_side_study(json.loads((tmp_path / "claims.json").read_text()), tmp_path, "final_abs_vhc_error_rad")


def test_wheeled_robot_study_end_to_end_on_both_engines(tmp_path: Path) -> None:
    res = run_study(load_study("ch5-wmr"), ("analytic", "mujoco"), 1.0, tmp_path, rrd=False, quiet=True)
    _check_side_study(res, tmp_path, "final_position_error_m")


def _check_side_study(res: dict, out: Path, main_metric: str) -> None:
    """Every run completed on both engines, every claim decided on each (its metrics are there), the
    headline counting them all, the table the task's own metrics, the files written."""
    assert res["engines"] == ["analytic", "mujoco"] and res["format"] == 2
    assert {(r["engine"], r["status"]) for r in res["runs"]} == {("analytic", "completed"), ("mujoco", "completed")}
    for c in res["claims"]:
        for e in res["engines"]:
            assert c["verdict"][e] in VERDICTS[:2], (c["id"], e, c["reason"].get(e))
            assert c["outcome"][e] != "not applicable"
            assert all(r["verdict"][e] in VERDICTS for r in c["readings"])
    for e in res["engines"]:
        assert sum(res["headline"][e].values()) == len(res["claims"])
    cols = [k for k, _ in res["table"]]
    assert main_metric in cols and "final_cm" not in cols
    assert "## Headline" in (out / "claims.md").read_text()
    assert all((out / e / "figures").is_dir() for e in res["engines"])
