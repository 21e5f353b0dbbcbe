"""The figure readings (snake_mj/scenarios/studies/readings.toml, docs/readings.md): each agrees
with the other readings of its run through the book's own relations (distance ≈ ∫ v_t dt,
λ̇ = K |ṽ_t| at a moving equilibrium), the corrected ones did not, every claim that cites a reading
tests its value, and the page is the data's."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments import readings
from snake_mj.experiments.study import load_study, study_names

ROOT = Path(__file__).resolve().parent.parent


def test_every_reading_agrees_with_the_others_of_its_run() -> None:
    rel = readings.relations(readings.load())
    assert rel, "no reading is checked by a relation"
    bad = [x for x in rel if not x["agrees"]]
    assert bad == [], bad


def test_the_corrected_readings_broke_the_book_s_relations() -> None:
    """λ̇ ≈ 0.5-0.8 rad/s (Fig. 2.8) against Fig. 2.7's ṽ_t ≈ −0.04 at K_v = 12, and ṽ_t ≈ −0.02 to
    −0.025 m/s (Fig. 3.3) against Fig. 3.2's path to x ≤ 4 m: both earlier readings disagree."""
    rel = {(x["id"], x["relation"]): x for x in readings.relations(readings.load())}
    assert rel[("fig2.8-smc-lamdot", "λ̇ = K |ṽ_t|")]["was_agrees"] is False
    assert rel[("fig3.3-tdc-vt", "distance ≈ ∫ v_t dt")]["was_agrees"] is False
    # the narrowed bands could not discriminate before: a snake that does not move passed c1-vt
    r = readings.load()
    assert r["fig2.7-c1-vt"].was[0] <= -0.05 <= r["fig2.7-c1-vt"].was[1]
    assert not r["fig2.7-c1-vt"].value[0] <= -0.05 <= r["fig2.7-c1-vt"].value[1]
    assert r["fig3.2-tdc-x"].was[0] <= 3.13 <= r["fig3.2-tdc-x"].was[1]  # C1's end point passed tdc-path-x
    assert not r["fig3.2-tdc-x"].value[0] <= 3.13 <= r["fig3.2-tdc-x"].value[1]


def test_a_claim_that_cites_a_reading_tests_its_value() -> None:
    known = readings.load()
    cited = set()
    for name in study_names():
        for c in load_study(name).claims:
            if c.reading is None:
                continue
            cited.add(c.reading)
            r = known[c.reading]
            assert c.rule == "range" and c.range == r.value, (name, c.id)
    # every reading is tested by a claim or checks another reading of its run
    checkers = {o.id for o in known.values() for x in readings.relations(known) if x["id"] != o.id and
                o.run == known[x["id"]].run}
    assert set(known) <= cited | checkers


def test_an_unknown_reading_is_refused(tmp_path: Path) -> None:
    study = tmp_path / "s.toml"
    study.write_text('[[runs]]\nlabel = "C1"\nscenario = "ch2-baseline"\n[[claims]]\nid = "x"\ntext = "t"\n'
                     'book = "b"\nreading = "fig9.9-none"\nrule = "range"\nmetric = "distance_m"\na = "C1"\n'
                     'range = [0.0, 1.0]\n')
    with pytest.raises(ScenarioError, match=r"claims\[0\]\.reading"):
        load_study(str(study))


def test_bad_readings_name_the_key(tmp_path: Path) -> None:
    good = readings.readings_path().read_text()
    p = tmp_path / "r.toml"
    p.write_text(good.replace('quantity = "final_x_m"', 'quantity = "speed"', 1))
    with pytest.raises(ScenarioError, match=r"readings\[0\]\.quantity"):
        readings.load(p)
    p.write_text(good.replace("value = [3.0, 3.5]", "value = [3.5, 3.0]", 1))
    with pytest.raises(ScenarioError, match=r"readings\[0\]\.value"):
        readings.load(p)


def test_the_readings_page_is_the_data_s() -> None:
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "readings_page.py"), "--check"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stdout + r.stderr
