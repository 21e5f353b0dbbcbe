"""A board reuses the runs of the package's own controllers that an earlier board of the same code
made (snake_mj/experiments/board_reuse.py): the same rows, only what changed is run again."""

from __future__ import annotations

import json
import os

import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments import board_reuse, leaderboard
from snake_mj.experiments.score import rule_at
from snake_mj.experiments.tasks import load_task
from snake_mj.outputs import provenance

TASK = ["planar-track-v2"]
DUR = 0.3


def _same(r: dict) -> dict:
    """A run's row (or a board's) without where it lies (its folder, where it was taken from) and
    the controller's timing, the machine's and not the run's."""
    out = {k: v for k, v in r.items() if k not in ("dir", "reused_from")}
    out["metrics"] = {k: v for k, v in r["metrics"].items() if k != "controller_us_per_step"}
    return out


@pytest.fixture
def mine(tmp_path) -> str:
    """A user's controller (the baseline law under another name), as ``file.py:Class``."""
    path = tmp_path / "mine.py"
    path.write_text("from controllers.baseline import BaselineController\n\n\n"
                    "class Mine(BaselineController):\n    kind = 'mine'\n")
    return f"{path}:Mine"


def test_a_board_run_again_runs_only_the_users_controller(tmp_path, mine) -> None:
    out = tmp_path / "board"
    a = leaderboard.run(TASK, ["baseline", "tdc", mine], 2, ("analytic",), DUR, out, quiet=True)
    assert a["reused_runs"] == 0 and not any("reused_from" in r for r in a["runs"])
    stamp = {r["dir"]: os.stat(os.path.join(r["dir"], "metrics.json")).st_mtime_ns for r in a["runs"]}
    b = leaderboard.run(TASK, ["baseline", "tdc", mine], 2, ("analytic",), DUR, out, quiet=True)
    assert b["reused_runs"] == 4  # C1 and C4 × 2 seeds; the user's 2 runs are made again
    assert [_same(r) for r in b["runs"]] == [_same(r) for r in a["runs"]]
    for r in b["runs"]:
        again = os.stat(os.path.join(r["dir"], "metrics.json")).st_mtime_ns != stamp[r["dir"]]
        assert again == (r["kind"] == mine), r["dir"]
        assert ("reused_from" in r) == (r["kind"] != mine)
    assert [_same(r) for r in b["rows"]] == [_same(r) for r in a["rows"]]
    assert "4 of 6 runs reused" in (out / "leaderboard.md").read_text()


def test_reuse_takes_the_same_runs_from_another_board_and_makes_the_rest(tmp_path) -> None:
    a = leaderboard.run(TASK, ["baseline"], 2, ("analytic",), DUR, tmp_path / "a", quiet=True)
    b = leaderboard.run(TASK, ["baseline", "smc"], 3, ("analytic",), DUR, tmp_path / "b", quiet=True,
                        reuse=(tmp_path / "a",))
    assert b["reused_runs"] == 2
    fresh = leaderboard.run(TASK, ["baseline", "smc"], 3, ("analytic",), DUR, tmp_path / "c", quiet=True)
    assert [_same(r) for r in b["runs"]] == [_same(r) for r in fresh["runs"]]  # as if every run were made
    from snake_mj.report import pages
    from snake_mj.report.markdown import Page

    page = Page(tmp_path / "pages", "b", "board", "leaderboard", "b/leaderboard.json")
    pages.leaderboard(tmp_path / "b", b, page)  # the results page says how many runs it took
    assert "2 of 6 runs reused from earlier boards of the same code" in "\n".join(page.lines)
    src = {r["seed"]: r["dir"] for r in a["runs"]}
    for r in b["runs"]:
        if "reused_from" in r:
            assert r["reused_from"] == src[r["seed"]] and r["dir"].startswith(str(tmp_path / "b"))
            for name in ("metrics.json", "timeseries.npz", "scenario.toml", board_reuse.ROW_FILE):
                here, there = os.path.join(r["dir"], name), os.path.join(src[r["seed"]], name)
                assert open(here, "rb").read() == open(there, "rb").read()


def test_other_code_packages_or_duration_reuse_nothing(tmp_path, monkeypatch) -> None:
    leaderboard.run(TASK, ["baseline"], 1, ("analytic",), DUR, tmp_path / "a", quiet=True)
    longer = leaderboard.run(TASK, ["baseline"], 1, ("analytic",), 0.4, tmp_path / "b", quiet=True,
                             reuse=(tmp_path / "a",))
    assert longer["reused_runs"] == 0
    same = provenance.provenance()
    newer = same | {"packages": same["packages"] | {"mujoco": "99.0.0"}}
    monkeypatch.setattr(provenance, "provenance", lambda: newer)  # another MuJoCo, the same commit
    upgraded = leaderboard.run(TASK, ["baseline"], 1, ("analytic",), DUR, tmp_path / "c", quiet=True,
                               reuse=(tmp_path / "a",))
    assert upgraded["reused_runs"] == 0
    monkeypatch.setattr(provenance, "provenance", lambda: same)
    monkeypatch.setattr(provenance, "code_revision", lambda: "other-commit/schema2")
    other = leaderboard.run(TASK, ["baseline"], 1, ("analytic",), DUR, tmp_path / "d", quiet=True,
                            reuse=(tmp_path / "a",))
    assert other["reused_runs"] == 0
    monkeypatch.undo()  # and the same code and machine again: the run is reused
    again = leaderboard.run(TASK, ["baseline"], 1, ("analytic",), DUR, tmp_path / "e", quiet=True,
                            reuse=(tmp_path / "a",))
    assert again["reused_runs"] == 1


def test_the_key_holds_the_task_rule_and_the_policy_files_bytes(tmp_path) -> None:
    from snake_mj.scenarios import load
    from snake_mj.scenarios.gains import policy_path, toml_value

    task = load_task("channel-v3")
    policy = tmp_path / "ppo.npz"
    policy.write_bytes(policy_path("channel-v3", "ppo", "analytic").read_bytes())
    sc = load(task.base, [*task.overrides, "controller.kind='policy'", f"controller.path={toml_value(str(policy))}"])
    rule = rule_at(task.success, 60.0)
    key = board_reuse.job_key(task.as_dict(), rule, sc, "analytic", False, leaderboard.BOARD_VERSION)
    assert key == board_reuse.job_key(task.as_dict(), rule, sc, "analytic", False, leaderboard.BOARD_VERSION)
    assert key != board_reuse.job_key(task.as_dict(), rule_at(task.success, 30.0), sc, "analytic",
                                      False, leaderboard.BOARD_VERSION)
    assert key != board_reuse.job_key(task.as_dict() | {"score": {}}, rule, sc, "analytic", False,
                                      leaderboard.BOARD_VERSION)
    assert key != board_reuse.job_key(task.as_dict(), rule, sc, "mujoco", False, leaderboard.BOARD_VERSION)
    policy.write_bytes(policy.read_bytes() + b"\0")  # a retrained policy under the same name
    assert key != board_reuse.job_key(task.as_dict(), rule, sc, "analytic", False, leaderboard.BOARD_VERSION)


def test_runs_whose_places_swapped_are_both_kept(tmp_path) -> None:
    """Two filed runs whose places swap (a board's labels moved): every source is read before any
    place is replaced."""
    x, y = tmp_path / "runs" / "t" / "x", tmp_path / "runs" / "t" / "y"
    for d, tag in ((x, "X"), (y, "Y")):
        d.mkdir(parents=True)
        (d / "metrics.json").write_text(tag)
        board_reuse.store(d, f"key-{tag}", {"controller": tag, "dir": str(d)})
    assert board_reuse.index([tmp_path]) == {"key-X": x, "key-Y": y}
    rows = board_reuse.take([(x, y, "X moved"), (y, x, "Y moved")])
    assert [(r["controller"], r["dir"], r["reused_from"]) for r in rows] == [("X moved", str(y), str(x)),
                                                                             ("Y moved", str(x), str(y))]
    assert (y / "metrics.json").read_text() == "X" and (x / "metrics.json").read_text() == "Y"
    assert json.loads((y / board_reuse.ROW_FILE).read_text())["key"] == "key-X"


def test_reuse_of_a_folder_that_is_no_board_names_it(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="--reuse"):
        leaderboard.run(TASK, ["baseline"], 1, ("analytic",), DUR, tmp_path / "a", quiet=True,
                        reuse=(tmp_path / "nothing-here",))
