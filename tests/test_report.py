"""``snake-mj report``: the results pages from the writers' own files (issue 25).

Short real runs of the study, leaderboard, cross-check, sweep and run writers; a bench row from
``run_case``; a synthetic ``tune.json`` (the tuning command is another issue's: its reader is
defensive, tested with a full and a sparse file).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from snake_mj import report
from snake_mj.cli import main

STUDY = """
title = "A two-run study"
book = "Figs. 2.4-2.11"

[[runs]]
label = "C1"
scenario = "ch2-baseline"

[[runs]]
label = "SMC"
scenario = "ch2-smc"

[[claims]]
id = "smc-torque-higher"
text = "SMC's torque norm is higher than C1's"
book = "§2.5.4"
rule = "direction"
metric = "mean_torque_norm_nm"
a = "SMC"
b = "C1"
direction = "higher"
readings = [{ name = "whole run", metric = "mean_torque_norm_nm_all" }, { name = "plain comparison", margin = 0.0 }]

[[claims]]
id = "c1-path-x"
text = "C1 ends near x = 3-3.5 m"
book = "Fig. 2.4"
rule = "range"
metric = "final_cm.0"
a = "C1"
range = [3.0, 3.5]
"""


def _links(page: Path) -> list[str]:
    """The relative targets of a page's Markdown images and links and of its HTML src attributes."""
    text = page.read_text()
    found = re.findall(r"\]\(([^)]+)\)", text) + re.findall(r'src="([^"]+)"', text)
    return [t for t in found if "://" not in t]


def _check_links(out: Path) -> None:
    for page in out.glob("*.md"):
        for target in _links(page):
            assert (out / target).is_file(), f"{page.name}: {target} missing"


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One folder of real, short results of every writer the report reads."""
    root = tmp_path_factory.mktemp("results")
    (root / "study.toml").write_text(STUDY)
    # 8 s: C1 and SMC form the gait and make the stall rule's progress (‖h‖ down to 0.12 rad, 21-25 mm
    # of the 13 mm asked), so the study decides its claims
    assert main(["study", str(root / "study.toml"), "--engine", "analytic", "--duration", "8", "--no-rrd",
                 "--out", str(root / "study")]) == 0
    assert main(["leaderboard", "--tasks", "planar-track-v2", "--controllers", "baseline", "--seeds", "1",
                 "--engine", "analytic", "--duration", "0.3", "--out", str(root / "board")]) == 0
    from snake_mj.experiments import crosscheck, sweep

    crosscheck.run((crosscheck.Case("gait-short", "gait", threshold=0.5),), 0.3, root / "crosscheck", workers=1)
    sweep.run("gait", {"controller.kp_t": [5.0, 10.0]}, engines=("analytic",), duration_s=0.3, out=root / "sweep")
    assert main(["run", "ch2-baseline", "--engine", "analytic", "--duration", "0.3", "--quiet",
                 "--set", "controller.KP=20.0", "--out", str(root / "runs" / "c1")]) == 0
    from snake_mj.experiments.bench import Case, run_case

    (root / "bench").mkdir()
    row = run_case(Case("ch2-baseline-analytic", "ch2-baseline", "analytic", 10, 0.2, numpy_duration_s=0.05,
                        repeats=2))
    (root / "bench" / "bench.json").write_text(json.dumps([row]))
    from snake_mj.outputs.provenance import record

    (root / "bench" / "provenance.json").write_text(json.dumps(record()))
    return root


def test_every_result_becomes_a_page(results: Path, tmp_path: Path) -> None:
    out = tmp_path / "pages"
    assert main(["report", str(results), "--out", str(out), "--note", "Short runs."]) == 0
    manifest = json.loads((out / "pages.json").read_text())
    assert {p["kind"] for p in manifest} == {"study", "leaderboard", "crosscheck", "sweep", "run", "bench"}
    files = {p["file"] for p in manifest}
    assert {"study.md", "leaderboard.md", "crosscheck.md", "sweep-gait.md", "run-c1.md", "bench.md"} == files
    assert all(p["commit"] != "not recorded" and p["date"] for p in manifest)
    _check_links(out)  # every figure, video and recording a page names was copied beside it
    index = (out / "index.md").read_text()
    assert all(f"]({f})" in index for f in files) and "Short runs." in index

    study = (out / "study.md").read_text()
    assert "Short runs." in study.split("## Claims")[0]
    assert "snake-mj study " in study and "--duration 8" in study  # the command of the provenance
    # a badge per engine with its measured value, as the rule reads it
    torque = next(line for line in study.splitlines() if "smc-torque-higher" in line and "sm-badge" in line)
    assert re.search(r'class="sm-badge sm-(confirmed|refuted|nmd)"><b>analytic</b> (confirmed|refuted|no measurable '
                     r'difference) · [+-]\d+%', torque)
    path_x = next(line for line in study.splitlines() if "c1-path-x" in line and "sm-badge" in line)
    assert "sm-refuted" in path_x  # 8 s: the CM is nowhere near x = 3 m
    # the headline counts at the top, the summary per claim, each reading's verdict
    head = study.split("## Headline")[1].split("## ")[0]
    assert study.index("## Headline") < study.index("## Claims")
    counts = json.loads((results / "study" / "claims.json").read_text())["headline"]["analytic"]
    row = next(line for line in head.splitlines() if line.startswith("| **analytic**"))
    assert all(f"{o} · {n}</span>" in row for o, n in counts.items()) and sum(counts.values()) == 2
    assert re.search(r"analytic: (robust|depends on reading \((whole run|plain comparison)[^)]*\))", torque)
    assert "no other reading" in path_x
    assert re.search(r"\| `smc-torque-higher` \| plain comparison \| .*sm-badge", study)
    assert study.count("](study/analytic/") >= 5 and "## Runs on analytic" in study

    board = (out / "leaderboard.md").read_text()
    assert "| C1 | " in board and re.search(r"\((0|100)%\)", board)
    assert (
        "snake-mj leaderboard --tasks planar-track-v2" in board
        and "![leaderboard](leaderboard/leaderboard.png)" in board
    )

    cc = (out / "crosscheck.md").read_text()
    assert "`gait-short`" in cc and ("sm-confirmed" in cc or "sm-refuted" in cc) and "](crosscheck/figures/" in cc

    sw = (out / "sweep-gait.md").read_text()
    assert sw.count("| `") >= 2 and "`controller.kp_t`" in sw and "](sweep-gait/figures/" in sw

    run = (out / "run-c1.md").read_text()
    assert "snake-mj run ch2-baseline --engine analytic --duration 0.3 --set controller.KP=20.0" in run
    assert "[run.rrd](run-c1/run.rrd)" in run and "`distance_m`" in run

    bench = (out / "bench.md").read_text()
    assert "`ch2-baseline-analytic`" in bench and "× faster than numpy" in bench
    assert "the fastest of its 2 timed loops" in bench
    assert "- **commit**: `not recorded`" not in bench  # from provenance.json beside bench.json


def test_main_job_page_with_video_and_frame(results: Path, tmp_path: Path) -> None:
    """The main job: the video copied and embedded, a frame of it as a PNG, the figures."""
    import imageio_ffmpeg

    run = results / "runs" / "c1"
    frames = np.zeros((12, 64, 96, 3), np.uint8)
    frames[:, :, :48, 0] = 255  # a red left half: the extracted frame must show it
    writer = imageio_ffmpeg.write_frames(str(tmp_path / "video.mp4"), (96, 64), fps=12, macro_block_size=16)
    writer.send(None)
    for f in frames:
        writer.send(f)
    writer.close()
    main_dir = tmp_path / "main-job"
    import shutil

    shutil.copytree(run, main_dir)
    shutil.copy(tmp_path / "video.mp4", main_dir / "video.mp4")
    out = tmp_path / "pages"
    manifest = report.build([main_dir], out)  # the first run with a video is the main job
    assert [p["file"] for p in manifest] == ["main.md"]
    page = (out / "main.md").read_text()
    assert '<video class="sm-video" controls preload="metadata" src="main/video.mp4" poster="main/frame.png">' in page
    assert "![cm path](main/figures/cm_path.png)" in page
    from PIL import Image

    frame = np.asarray(Image.open(out / "main" / "frame.png"))
    assert frame.shape[:2] == (64, 96) and frame[:, :40, 0].mean() > 200 and frame[:, 56:, 0].mean() < 50
    _check_links(out)


def test_a_claims_json_of_the_first_format_still_gives_a_page(tmp_path: Path) -> None:
    """A claims.json written before the readings (no format, headline, readings, outcome, table):
    the headline counted from its verdicts, its claims without summaries, the snake's columns."""
    old = {"chapter": "ch9", "title": "Chapter 9: old", "book": "Fig. 9.1", "engines": ["analytic", "mujoco"],
           "duration_s": None, "wall_time_s": 1.0, "rules": {"direction_margin": 0.05, "size_band": [0.5, 1.5]},
           "runs": [{"label": "A", "engine": "analytic", "status": "completed", "reason": "",
                     "metrics": {"distance_m": 3.2}}],
           "claims": [{"id": "far", "text": "A goes far", "book": "q", "rule_text": "distance_m of A in [3, 4]",
                       "measured": {"analytic": {"A": 3.2}, "mujoco": {}},
                       "verdict": {"analytic": "confirmed", "mujoco": "not applicable"},
                       "reason": {"mujoco": "run 'A' not run"}}]}
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "claims.json").write_text(json.dumps(old))
    out = tmp_path / "pages"
    report.build([tmp_path / "r"], out)
    page = (out / "ch9.md").read_text()
    assert re.search(r"\| \*\*analytic\*\* \| .*confirmed · 1</span>.*not applicable · 0</span>", page)
    assert re.search(r"\| \*\*mujoco\*\* \| .*confirmed · 0</span>.*not applicable · 1</span>", page)
    assert "analytic: no readings recorded" in page and "| distance [m] |" in page and "| A | " in page


def test_tune_json_read_defensively(tmp_path: Path) -> None:
    full = {"task": "planar-track-v2", "controller": "baseline", "engine": "mujoco",
            "budget": {"trials": 3, "seeds": 2, "duration_s": 30.0, "tuning_seeds": [100, 101]},
            "trials": [{"number": 0, "state": "COMPLETE", "value": 0.41, "params": {"KP": 12.5, "KD": 3.0}},
                       {"number": 1, "state": "PRUNED", "value": None, "params": {"KP": 800.0, "KD": 1.0}},
                       {"number": 2, "state": "FAIL", "params": {"KP": 0.5}, "reason": "diverged"}],
            "best": {"number": 0, "value": 0.41, "params": {"KP": 12.5, "KD": 3.0}},
            "provenance": {"git_commit": "0123456789abcdef", "date": "2026-12-20T10:00:00+00:00", "cpu": "a CPU",
                           "command": "snake-mj tune planar-track-v2 --controller baseline --engine mujoco"}}
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "tune.json").write_text(json.dumps(full))
    (tmp_path / "a" / "figures").mkdir()
    from PIL import Image

    Image.new("RGB", (40, 30), "white").save(tmp_path / "a" / "figures" / "optimization_history.png")
    sparse = {"trials": [{"number": 0, "state": "COMPLETE", "values": [0.2], "params": {"eta": 4.0}},
                         {"number": 1, "state": "COMPLETE", "value": 0.3, "params": {"eta": 8.0}}]}
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "tune.json").write_text(json.dumps(sparse))
    out = tmp_path / "pages"
    manifest = report.build([tmp_path / "a", tmp_path / "b"], out)
    assert {p["file"] for p in manifest} == {"tune-planar-track-v2-baseline-mujoco.md", "tune-b.md"}
    page = (out / "tune-planar-track-v2-baseline-mujoco.md").read_text()
    assert "## Trials (3: 1 COMPLETE, 1 FAIL, 1 PRUNED)" in page and "Trial 0, value 0.41." in page
    assert "| `KP` | 12.5 |" in page and "| tuning_seeds | (100, 101) |" in page
    assert "`0123456789ab`" in page and "snake-mj tune planar-track-v2" in page
    assert "](tune-planar-track-v2-baseline-mujoco/figures/optimization_history.png)" in page
    sparse_page = (out / "tune-b.md").read_text()
    assert "not recorded in tune.json" in sparse_page and "the highest value of the completed trials" in sparse_page
    assert "Trial 1, value 0.3." in sparse_page and "| 0 | <span" in sparse_page and "| 0.2 |" in sparse_page
    assert "- **commit**: `not recorded`" in sparse_page
    _check_links(out)


def test_bad_input_is_an_error_naming_it(tmp_path: Path, capsys) -> None:
    assert main(["report", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 2
    assert "nope" in capsys.readouterr().err
    keep = tmp_path / "mine"
    keep.mkdir()
    (keep / "notes.txt").write_text("not the report's")
    (tmp_path / "r").mkdir()
    assert main(["report", str(tmp_path / "r"), "--out", str(keep)]) == 2
    assert "--out" in capsys.readouterr().err and (keep / "notes.txt").exists()  # never emptied
    (tmp_path / "r" / "claims.json").write_text("{not json")
    assert main(["report", str(tmp_path / "r"), "--out", str(tmp_path / "o")]) == 2
    assert "claims.json" in capsys.readouterr().err


def test_provenance_records_the_command_and_date(results: Path) -> None:
    for name in ("study/claims.json", "board/leaderboard.json", "crosscheck/crosscheck.json", "sweep/sweep.json",
                 "bench/provenance.json"):
        d = json.loads((results / name).read_text())
        prov = d.get("provenance", d)
        assert prov["date"] and prov["cpu"] and (prov["git_commit"] or prov["source_sha256"]), name
    cmd = json.loads((results / "board" / "leaderboard.json").read_text())["provenance"]["command"]
    assert cmd.startswith("snake-mj leaderboard --tasks planar-track-v2 --controllers baseline")


def test_a_board_of_tuned_gains_gets_its_own_page(tmp_path: Path) -> None:
    """The board of book against tuned gains (``--gains both``) is a page beside the book board's."""
    taken: set[str] = set()
    book = report._page_for("leaderboard.json", tmp_path / "a", {"gains": "book"}, tmp_path, taken)
    tuned = report._page_for("leaderboard.json", tmp_path / "b", {"gains": "both", "seed_start": 0}, tmp_path, taken)
    assert (book.slug, book.title) == ("leaderboard", "Leaderboard")
    assert tuned.slug == "leaderboard-tuned" and "tuned gains, seeds from 0" in tuned.title
    one = report._page_for("leaderboard.json", tmp_path / "c", {"gains": "both", "seed_start": 3,
                                                                "tasks": [{"name": "channel-v3"}]}, tmp_path, taken)
    assert one.slug == "leaderboard-tuned-channel-v3"
    assert one.title == "Leaderboard: book and tuned gains on channel-v3, seeds from 3"


def test_executor_throughput_page_gives_the_per_run_costs(tmp_path: Path) -> None:
    """scripts/bench_executors.py's bench.json (its layout: ``summary`` per configuration, the nested
    ``one_run`` and ``folder`` costs): the throughput table against local with one worker, and every
    per-run cost a cluster's throughput depends on, with its unit."""
    d = {"scenario": "gait", "engine": "analytic", "duration_s": 2.0, "runs": 20, "cpus": 2,
         "one_run": {"simulate_s": 0.21, "write_run_s": 1.96}, "driver_plan_s_per_run": 0.0025,
         "folder": {"bytes_per_run": 105387, "files_per_run": 3, "npz_bytes": 96515, "driver_write_s": 0.00062},
         "ray_task_round_trip_s": 0.00216,
         "summary": {"local1": {"runs_per_min_best": 265.0, "runs_per_min_median": 240.0,
                                "executor_start_s_median": 0.0},
                     "ray2": {"runs_per_min_best": 178.0, "runs_per_min_median": 120.0,
                              "executor_start_s_median": 5.5}},
         "provenance": {"git_commit": "0123456789abcdef", "date": "2026-12-22T05:23:17+00:00", "cpu": "a CPU",
                        "command": "python scripts/bench_executors.py"}}
    (tmp_path / "ex").mkdir()
    (tmp_path / "ex" / "bench.json").write_text(json.dumps(d))
    out = tmp_path / "pages"
    report.build([tmp_path / "ex"], out)
    page = (out / "executors.md").read_text()
    assert "| ray2 | 120 | 178 | 0.5 | 5.5 |" in page
    assert "## What a run costs" in page
    for what, value, unit in (("a run's simulation, in one process", "0.21", "s"),
                              ("writing its folder with its figures, in one process", "1.96", "s"),
                              ("a run folder a Ray worker returns (a sweep's, without figures)", "105", "kB"),
                              ("the driver writing one such folder", "0.62", "ms"),
                              ("a Ray task's round trip (no-op tasks)", "2.16", "ms"),
                              ("the driver's planning per run (resolve the scenario, hash the id)", "2.5", "ms")):
        assert f"| {what} | {value} | {unit} |" in page


def test_numbers_read_as_numbers() -> None:
    """Three significant digits below 1000, whole units from 1000 to 1e5 (Python's ``g`` would give
    1.54e+03 s for a board's wall time), exponents only outside."""
    from snake_mj.report.markdown import fmt

    assert [fmt(x) for x in (0.0, 0.0123, 1.234, 152.55, 999.4)] == ["0", "0.0123", "1.23", "153", "999"]
    assert [fmt(x) for x in (999.6, 1537.1, 2049.6, 99999.0, -1537.1)] == ["1000", "1537", "2050", "99999", "-1537"]
    assert [fmt(x) for x in (1.5e5, 2.16e-4)] == ["1.50e+05", "2.16e-04"]
    assert fmt(1537) == "1537" and fmt(None) == "–" and fmt([1.0, 2049.6]) == "(1, 2050)"


def test_bench_page_says_how_much_the_machine_moved_each_controller_case(tmp_path: Path) -> None:
    rows = [{"name": "ch2-baseline-mujoco", "group": "main", "engine": "mujoco", "controller": "baseline",
             "baseline": "baseline", "per_step_us": 100.0, "per_step_us_all": [100.0, 120.0, 101.0], "repeats": 3,
             "ratio_to_baseline": 1.0, "status": "completed"},
            {"name": "ch2-smc-mujoco", "group": "controllers", "engine": "mujoco", "controller": "smc",
             "per_step_us": 200.0, "per_step_us_all": [300.0, 200.0, 250.0], "repeats": 3,
             "ratio_to_baseline": 2.0, "law_us_per_step": 2.25, "status": "completed"},
            {"name": "ch2-asmc-mujoco", "group": "controllers", "engine": "mujoco", "controller": "asmc",
             "per_step_us": 150.0, "ratio_to_baseline": 1.5, "status": "completed"},  # a row from before repeats
            {"name": "memory-ch2-baseline-mujoco-300s", "group": "memory", "engine": "mujoco", "per_step_us": 150.0,
             "per_step_us_all": [150.0], "repeats": 1, "peak_rss_mb": 293.0, "status": "completed"}]
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "bench.json").write_text(json.dumps(rows))
    out = tmp_path / "pages"
    report.build([tmp_path / "b"], out)
    page = (out / "bench.md").read_text()
    assert "the fastest of its 3 timed loops" in page and "| slowest / fastest |" in page
    assert "Timed once: `memory-ch2-baseline-mujoco-300s`." in page
    # case, controller, per step, × floor, × baseline, above the floor, own, law in block, in blocks, solver
    # iterations, spread
    assert "| `ch2-baseline-mujoco` | baseline | 100 | – | 1 | – | – | – | – | – | 1.2 |" in page
    assert "| `ch2-smc-mujoco` | smc | 200 | – | 2 | – | – | 2.25 | – | – | 1.5 |" in page
    assert "| `ch2-asmc-mujoco` | asmc | 150 | – | 1.5 | – | – | – | – | – | – |" in page
    assert "at a time" not in page  # a bench from before the memory cases ran together says nothing of it
    rows[-1]["concurrent_cases"] = 2
    (tmp_path / "b" / "bench.json").write_text(json.dumps(rows))
    report.build([tmp_path / "b"], out)
    page = (out / "bench.md").read_text()
    assert ("## Memory\n\nThe memory cases ran 2 at a time, each in a fresh process of its own: a process's peak "
            "memory is its own, and its time, with a neighbour, is not shown.") in page
    assert "Timed once" not in page  # its time is not shown, so not called timed either


def test_the_pages_are_rebuilt_from_the_data_beside_them(results: Path, tmp_path: Path) -> None:
    """Each page's folder holds its result file (portable paths) and its assets at their result-folder
    paths: `snake-mj report --rebuild` writes every page and the index again from them alone, equal to
    what the runs gave, after the runs are gone."""
    import shutil

    copy = tmp_path / "results"
    shutil.copytree(results, copy)
    out = tmp_path / "pages"
    assert main(["report", str(copy), "--out", str(out), "--note", "Short runs.", "--summary", "It took 1 s."]) == 0
    first = {p.name: p.read_text() for p in out.glob("*.md")}
    manifest = json.loads((out / "pages.json").read_text())
    for e in manifest:
        data = json.loads((out / e["data"]).read_text())
        assert str(copy) not in json.dumps(data) and not Path(e["source"]).is_absolute()
    shutil.rmtree(copy)  # the runs are gone
    for p in out.glob("*.md"):
        p.unlink()
    assert main(["report", "--rebuild", str(out)]) == 0
    assert {p.name: p.read_text() for p in out.glob("*.md")} == first
    _check_links(out)


def test_the_committed_pages_are_their_committed_data_s(tmp_path: Path) -> None:
    """docs/results: every page is what `snake-mj report --rebuild` gives from the data beside it."""
    import shutil

    committed = Path(__file__).resolve().parent.parent / "docs" / "results"
    assert (committed / "report.json").is_file(), "docs/results has no data beside its pages: scripts/make_results.sh"
    copy = tmp_path / "results"
    shutil.copytree(committed, copy)
    report.rebuild(copy)
    for page in committed.glob("*.md"):
        assert (copy / page.name).read_text() == page.read_text(), f"{page.name}: not what its data gives"
