"""Every available scenario on every engine it supports runs 0.5 s and ends ``completed`` with every
metric finite or null (dm_control's suite-test pattern): a new scenario cannot land broken."""

from __future__ import annotations

import math

import pytest

from snake_mj.api import simulate
from snake_mj.outputs.metrics import compute
from snake_mj.scenarios import catalog_names, load


def _cases() -> list[tuple[str, str]]:
    out = []
    for name in catalog_names():
        out += [(name, e) for e in load(name).engines]
    return out


def _finite_or_null(v) -> bool:
    if isinstance(v, dict):
        return all(_finite_or_null(x) for x in v.values())
    if isinstance(v, list):
        return all(_finite_or_null(x) for x in v)
    return v is None or not isinstance(v, float) or math.isfinite(v)


@pytest.mark.parametrize("name,engine", _cases(), ids=lambda x: x)
def test_scenario_runs_half_a_second(name: str, engine: str) -> None:
    res = simulate(load(name), engine, duration_s=0.5)
    assert res.status == "completed", res.reason
    m = compute(res)
    assert m["status"] == "completed" and m["control_steps"] == 500
    bad = [k for k, v in m.items() if not _finite_or_null(v)]
    assert not bad, bad
    for s in res.signals:
        assert s in res.timeseries or s.startswith("mu_") or s in ("ct", "cn"), s


def test_catalog_has_available_scenarios_on_both_engines() -> None:
    cases = _cases()
    assert {e for _, e in cases} == {"analytic", "mujoco"} and len(cases) >= 8
