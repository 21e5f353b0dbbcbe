"""The benchmark layer: released tasks, the score, the executor, the leaderboard."""

from __future__ import annotations

import hashlib
import json

import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments import leaderboard, tasks
from snake_mj.experiments.score import mean_ci95, score, success
from snake_mj.parallel.executor import run_all

RULE = {"min_distance_m": 0.1, "max_rms_head_angle_error_rad": 0.1}
SCALES = {"head_scale_rad": 0.05, "torque_scale_nm": 1.0}
GOOD = {"status": "completed", "distance_m": 1.0, "rms_head_angle_error_rad": 0.0, "mean_vt_mps": 0.05,
        "mean_torque_norm_nm": 0.0}

RELEASED = {  # sha256 of each released task file: a released task never changes (a change is a new version)
    "planar-track-v1": "7ba61e493a11c9bb425234e2ac151e53920135fbdfd10b05607c9f79dabad842",  # retired
    "planar-uncertain-v1": "1d8da129cc55dbd2dab58ba6aa57aae41764150ef27ccb3b02b1c99b476830c8",  # retired
    "channel-v1": "fc284feef3bb6cca1b1e154c8c1d82e3c2dbf89e2fee1b174c83f474329f210e",  # retired
    "channel-v2": "515148eae71f19d558fd8e0b78c01002d1670a6920d0e4933613972ac65db32c",  # retired
    "planar-track-v2": "49b3990345fdcc9c4d9c9a8af17680a1e70a021f1216027f7df4bec19683ce62",
    "planar-uncertain-v2": "453f6ced412572e36aa6eddbededb95c32199ec39133650b30f0b42a3c68a419",
    "channel-v3": "6c3b0371088874195664b5c81dd23e4098e2dd6d33b7a2248ca63c6c08e81ba3",
}


def test_released_tasks_do_not_change() -> None:
    for name, digest in RELEASED.items():
        text = (tasks.tasks_dir() / f"{name}.toml").read_bytes()
        assert hashlib.sha256(text).hexdigest() == digest, f"{name} changed: release it as a new version"
    assert set(tasks.task_names(include_retired=True)) >= set(RELEASED)


def test_a_retired_task_is_off_the_board_and_runs_as_released() -> None:
    """channel-v1 is retired (superseded by channel-v2): not among the default tasks, its file
    unchanged, and loading it pins the defaults of its release (the joint damping, MuJoCo's native
    wall friction, the 1 ms step), so that it gives what it gave."""
    from snake_mj.scenarios import load

    assert "channel-v1" not in tasks.task_names() and "channel-v3" in tasks.task_names()
    t = tasks.load_task("channel-v1")
    sc = load(t.base, list(t.overrides))
    assert sc["channel"]["damping"] == "joint" and sc["mujoco"]["wall_friction"] == "native"
    assert sc["physics_dt_s"] == 0.001
    v2 = tasks.load_task("channel-v2")
    sc = load(v2.base, list(v2.overrides))
    assert sc["channel"]["damping"] == "link" and sc["mujoco"]["wall_friction"] == "applied"


def test_score_is_one_for_perfect_tracking_and_zero_for_failure() -> None:
    s, terms = score(GOOD, RULE, SCALES, 0.05)
    assert s == pytest.approx(1.0) and set(terms) == {"tracking", "progress", "effort"}
    assert score({**GOOD, "status": "diverged"}, RULE, SCALES, 0.05)[0] == 0.0
    assert score({**GOOD, "distance_m": 0.05}, RULE, SCALES, 0.05)[0] == 0.0  # stalled
    assert score({**GOOD, "rms_head_angle_error_rad": 0.2}, RULE, SCALES, 0.05)[0] == 0.0
    half = score({**GOOD, "mean_vt_mps": 0.025, "mean_torque_norm_nm": 1.0}, RULE, SCALES, 0.05)[0]
    assert half == pytest.approx(0.4 + 0.4 * 0.5 + 0.2 * 0.36787944, rel=1e-6)
    assert score({**GOOD, "mean_vt_mps": 0.2}, RULE, SCALES, 0.05)[1]["progress"] == 0.0  # overspeed is no progress


def test_success_reasons_and_channel_rule() -> None:
    assert success(GOOD, RULE) == (True, "")
    assert "stalled" in success({**GOOD, "distance_m": 0.0}, RULE)[1]
    ok, why = success({**GOOD, "all_links_inside": False}, {**RULE, "inside_channel": True})
    assert not ok and "channel" in why


def test_confidence_interval() -> None:
    assert mean_ci95([0.3]) == (0.3, None)
    m, ci = mean_ci95([0.0, 1.0])
    assert m == 0.5 and ci == pytest.approx(12.7062047 * 0.70710678 / 1.41421356, rel=1e-6)
    assert mean_ci95([]) == (None, None)


def _boom(x: int) -> dict:
    if x == 2:
        raise RuntimeError("no")
    return {"x": x}


@pytest.mark.parametrize("workers", [1, 2])
def test_executor_keeps_order_and_failures(workers: int) -> None:
    out = run_all(_boom, [1, 2, 3], workers)
    assert out[0] == {"x": 1} and out[2] == {"x": 3}
    assert out[1]["status"] == "failed" and "RuntimeError: no" in out[1]["reason"]


def test_board_shape_and_reproducibility(tmp_path) -> None:
    a = leaderboard.run(["planar-track-v2"], ["baseline", "tdc"], 2, ("analytic",), 0.3, tmp_path / "a")
    b = leaderboard.run(["planar-track-v2"], ["baseline", "tdc"], 2, ("analytic",), 0.3, tmp_path / "b")
    assert a["version"] == leaderboard.BOARD_VERSION and [t["name"] for t in a["tasks"]] == ["planar-track-v2"]
    row = a["rows"][0]
    assert set(row) >= {"controller", "task", "engine", "n_seeds", "success_rate", "success_wilson", "score_mean",
                        "iqm", "iqm_lo", "iqm_hi", "rank", "tied_with_above", "terms", "failure_counts", "metrics"}
    assert row["n_seeds"] == 2 and row["metrics"]["controller_us_per_step"] > 0
    assert [r["score_mean"] for r in a["rows"]] == [r["score_mean"] for r in b["rows"]]
    assert [r["metrics"]["rms_head_angle_error_rad"] for r in a["rows"]] == \
        [r["metrics"]["rms_head_angle_error_rad"] for r in b["rows"]]
    on_disk = json.loads((tmp_path / "a" / "leaderboard.json").read_text())
    assert on_disk["rows"] == json.loads(json.dumps(a["rows"]))
    md = (tmp_path / "a" / "leaderboard.md").read_text()
    assert (tmp_path / "a" / "leaderboard.png").exists() and "| 1 |" in md
    # the seeded bootstrap: the same intervals, and the same page but for the timings and the folder
    assert [(r["iqm"], r["iqm_lo"], r["iqm_hi"], r.get("p_above_next")) for r in a["rows"]] == \
        [(r["iqm"], r["iqm_lo"], r["iqm_hi"], r.get("p_above_next")) for r in b["rows"]]
    assert _without_times(md) == _without_times((tmp_path / "b" / "leaderboard.md").read_text())
    seeds = {r["seed"] for r in a["runs"]}
    assert seeds == {0, 1}


def _without_times(md: str) -> str:
    """The page without what differs between two runs of the same board: the wall time and the
    µs/step column (the machine's), the commit line's folder."""
    import re

    out, drop = [], None
    for ln in re.sub(r"wall time \d+ s", "wall time", md).splitlines():
        cells = ln.split("|")
        if ln.startswith("| rank"):
            drop = cells.index(" µs/step ") if " µs/step " in cells else None
        if ln.startswith("|") and drop is not None and len(cells) > drop:
            cells[drop] = ""
        out.append("|".join(cells))
    return "\n".join(out)


def test_a_failing_controller_is_a_row_with_its_reason(tmp_path, failing_controller) -> None:
    bad = failing_controller
    res = leaderboard.run(["planar-track-v2"], ["baseline", f"{bad}:Bad"], 1, ("analytic",), 0.2, tmp_path / "o")
    rows = {r["controller"]: r for r in res["rows"]}
    assert rows[f"{bad}:Bad"]["success_rate"] == 0.0 and rows[f"{bad}:Bad"]["score_mean"] == 0.0
    assert any("broken on purpose" in f or "failed" in f for f in rows[f"{bad}:Bad"]["failures"])
    assert rows["C1"]["n_seeds"] == 1


@pytest.mark.parametrize("kw,key", [(dict(tasks=["nope-v1"]), "--tasks"), (dict(seeds=0), "--seeds"),
                                    (dict(controllers=["no-such"]), "controller.kind"),
                                    (dict(tasks=["channel-v3"], controllers=["tdc"]), "--controllers")])
def test_bad_board_input_names_it(kw: dict, key: str, tmp_path) -> None:
    args = dict(tasks=["planar-track-v2"], controllers=None, seeds=1, engines=("analytic",), duration_s=0.1,
                out=tmp_path)
    args.update({k if k != "tasks" else "tasks": v for k, v in kw.items()})
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        leaderboard.run(**args)


def test_board_figure_keeps_a_deep_controller_path_on_the_page(tmp_path) -> None:
    """A user controller given by a deep file path is labelled by its file name, so the figure lays
    out without matplotlib's 'Tight layout not applied' warning (it fired at a 150-character path)."""
    import warnings

    from snake_mj.outputs import figures

    deep = "/tmp/" + "a-very-deep-folder/" * 8 + "mine.py:Mine"
    rows = [{"task": "planar-track-v2", "engine": "analytic", "controller": c, "iqm": 0.5, "iqm_lo": 0.4,
             "iqm_hi": 0.6, "rank": 1, "tied_with_above": c != "C1", "success_rate": 1.0} for c in ("C1", deep)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figures.leaderboard_figure(rows, tmp_path / "board.png")
    assert (tmp_path / "board.png").stat().st_size > 0
    assert figures._board_label(deep) == "mine.py:Mine"
    assert figures._board_label("x" * 60).endswith("…") and len(figures._board_label("x" * 60)) == 40
