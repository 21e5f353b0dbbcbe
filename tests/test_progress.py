"""The long commands' progress (snake_mj.parallel.progress): counted from the executors' finished rows,
shown on a terminal only, never with ``--quiet``."""

from __future__ import annotations

import io

import pytest

from snake_mj.cli import build_parser, main
from snake_mj.parallel.executor import LocalExecutor, run_all
from snake_mj.parallel.progress import Progress, is_terminal


class FakeTerminal(io.StringIO):
    """A stream that says it is a terminal (what the bar is written to)."""

    def isatty(self) -> bool:
        return True


ROWS = [{"status": "completed"}, {"status": "failed", "reason": "x"}, {"status": "diverged"},
        {"status": "unavailable"}, {"x": 1}]


def test_on_a_terminal_it_shows_done_out_of_total_and_the_failures() -> None:
    term = FakeTerminal()
    with Progress(len(ROWS), "board", stream=term) as p:
        assert p.shown
        returned = [p(r) for r in ROWS]
    assert returned == ROWS  # it passes the rows through (it can wrap an iterator)
    assert (p.done, p.failed, p.total) == (5, 2, 5)  # failed and diverged are failures; the rest are not
    out = term.getvalue()
    assert "board" in out and "5/5" in out and "2 failed" in out and "run" in out


@pytest.mark.parametrize("stream,quiet", [(io.StringIO(), False), (FakeTerminal(), True)])
def test_it_prints_nothing_when_not_a_terminal_or_quiet(stream, quiet: bool) -> None:
    with Progress(len(ROWS), "board", quiet=quiet, stream=stream) as p:
        for r in ROWS:
            p(r)
    assert not p.shown and stream.getvalue() == ""
    assert (p.done, p.failed) == (5, 2)  # counted all the same


def test_more_runs_can_be_added_and_streams_without_isatty_are_no_terminal() -> None:
    term = FakeTerminal()
    with Progress(2, "sweep", stream=term) as p:
        p({"status": "failed"})
        p.add(1)  # its retry
        p({"status": "completed"})
        p({"status": "completed"})
    assert (p.total, p.done, p.failed) == (3, 3, 1) and "3/3" in term.getvalue()
    assert not is_terminal(object())
    closed = io.StringIO()
    closed.close()
    assert is_terminal(closed) is False  # its isatty raises ValueError
    assert not Progress(0, "empty", stream=FakeTerminal()).shown  # nothing to do: no bar


def _job(x: int) -> dict:
    if x == 2:
        raise RuntimeError("no")
    return {"x": x, "status": "diverged" if x == 3 else "completed"}


@pytest.mark.parametrize("workers", [1, 2])
def test_the_executor_reports_every_row_as_it_finishes(workers: int) -> None:
    seen: list[dict] = []
    out = LocalExecutor(workers).map(_job, [1, 2, 3, 4], on_result=seen.append)
    assert sorted(map(str, seen)) == sorted(map(str, out)) and len(seen) == 4
    p = Progress(4, "t", stream=io.StringIO())
    run_all(_job, [1, 2, 3, 4], workers, on_result=p)
    assert (p.done, p.failed) == (4, 2)  # the raising job (a failed row) and the diverged one


@pytest.mark.parametrize("argv", [["leaderboard"], ["sweep", "gait"], ["study", "ch2"], ["crosscheck"],
                                  ["compile"]])
def test_the_long_commands_accept_quiet(argv: list[str]) -> None:
    assert build_parser().parse_args(argv + ["--quiet"]).quiet is True
    assert build_parser().parse_args(argv).quiet is False


def test_a_board_on_a_terminal_shows_its_progress_and_none_with_quiet(tmp_path, monkeypatch) -> None:
    argv = ["leaderboard", "--tasks", "planar-track-v2", "--controllers", "baseline", "smc", "--seeds", "1",
            "--engine", "analytic", "--duration", "0.1"]
    for quiet in (False, True):
        term = FakeTerminal()
        monkeypatch.setattr("sys.stderr", term)
        assert main(argv + ["--out", str(tmp_path / str(quiet))] + (["--quiet"] if quiet else [])) == 0
        bar = "leaderboard" in term.getvalue() and "2/2" in term.getvalue() and "0 failed" in term.getvalue()
        assert bar is (not quiet), term.getvalue()
