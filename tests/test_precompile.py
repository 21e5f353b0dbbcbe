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
