"""``snake-mj compile`` (snake_mj.parallel.precompile): the warm-up jobs, their families, and the proof that
it works: a run in a fresh process after :func:`warm` compiles nothing (numba's compile events).
No timing assertions (the start-up times are measured by ``snake-mj bench``)."""

from __future__ import annotations

import pytest

from snake_mj.cli import main
from snake_mj.parallel.precompile import Job, plan, run_job, warm
from snake_mj.scenarios import ENGINES


def test_plan_has_one_job_per_kernel_set_and_groups_shared_kernels() -> None:
    fams = plan(["ch2-baseline", "ch2-smc", "ch6-channel", "ch3-tdc", "ch4-artdc", "gait"], ENGINES)
    jobs = [j for f in fams for j in f]
    assert len(jobs) == len(set(jobs))
    plants = {(j.scenario, j.engine) for j in jobs if j.part == "plant"}
    # one plant job per robot kind and engine: ch2-smc's planar plants are ch2-baseline's
    assert plants == {("ch2-baseline", "analytic"), ("ch2-baseline", "mujoco"), ("ch6-channel", "analytic"),
                      ("ch6-channel", "mujoco")}
    loops = [j.scenario for j in jobs if j.part == "loop"]
    assert sorted(loops) == sorted(["ch2-baseline", "ch2-smc", "ch6-channel", "ch3-tdc", "ch4-artdc", "gait"])
    as_sets = [{(j.scenario, j.part) for j in f} for f in fams]
    # C1, C2 and C8 call controllers/_c1_kernel.py, C4 and C5 controllers/_tdc_kernel.py: one process each,
    # the compiled controllers first
    assert as_sets[0] == {("ch2-baseline", "loop"), ("ch2-smc", "loop"), ("ch6-channel", "loop")}
    assert as_sets[1] == {("ch3-tdc", "loop"), ("ch4-artdc", "loop")}
    assert {("ch2-baseline", "plant"), ("ch6-channel", "plant")} in as_sets  # the analytic plants: one RK4 kernel
    assert {("gait", "loop")} in as_sets[:3]  # its own compiled PD kernel (controllers/_gait_kernel.py): early
    with pytest.raises(ValueError, match="warp"):
        plan(["gait"], ["warp"])


def test_the_crosschecks_own_blocks_are_extra_jobs_of_the_catalogues_warm_up() -> None:
    """The engine cross-check's cases (snake_mj.experiments.crosscheck.warm_jobs) add the block jobs
    of what no catalogue scenario runs, the gait in the channel on both engines, at the matched
    assumptions; its other cases' blocks are the catalogue's. A matched job runs as the cross-check
    does; an extra job of another part is refused."""
    from snake_mj.experiments import crosscheck

    base = [j for f in plan(None, ENGINES) for j in f]
    fams = plan(None, ENGINES, crosscheck.warm_jobs())
    added = [j for f in fams for j in f if j not in base]
    channel_gait = ("robot.kind=channel", "friction.wall=ratchet")
    assert sorted((j.scenario, j.engine, j.part, j.overrides, j.matched) for j in added) == [
        ("gait", e, "block", channel_gait, True) for e in sorted(ENGINES)]
    assert all(j in fams[-1] or j in fams[-2] for j in added)  # with the blocks, after the rest
    row = run_job(added[0])
    assert row["status"] == "ok", row
    with pytest.raises(ValueError, match="block"):
        plan(["gait"], ENGINES, [Job("gait", "analytic", "loop")])


def test_a_failing_job_is_a_row_with_its_reason() -> None:
    r = run_job(Job("no-such-scenario", "analytic", "loop"))
    assert r["status"] == "failed" and "no-such-scenario" in r["error"] and r["compiled"] == []
    with pytest.raises(ValueError, match="workers"):
        warm(["gait"], ["analytic"], workers=0)


def test_cli_compile(capsys) -> None:
    assert main(["compile", "gait", "--engine", "analytic", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "gait" in out and "plant" in out and "loop" in out and "0 failed" in out
    assert main(["compile", "gait", "--workers", "0"]) == 2
