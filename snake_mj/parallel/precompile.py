"""``snake-mj compile``: fill numba's on-disk cache for the scenarios' kernels, in parallel processes.

numba compiles a kernel the first time it is called, and one process compiles one kernel at a
time (a process-wide lock): the first run of ``ch2-baseline`` and ``ch6-channel`` in one process
spends 11.9 s compiling on this machine, the whole catalogue on both engines about 40 s. The
kernels of a run fall into two independent sets, the plant's (the analytic RK4, MuJoCo's
compiled read-out) and the rest (the controller's fused step, the loop's bookkeeping). This
module compiles each set in its own process by running the real loop for two control steps with
the other set on the numpy reference path (``kernels = "numpy"``), so that every kernel sees the
argument types of a real run (no hand-written signatures to drift); the runs that follow load
everything from the cache (``tests/test_precompile.py`` checks that a run after :func:`warm`
compiles nothing).

Jobs that share compiled kernels run in one process, one after the other, so that no kernel is
compiled twice at the same time: the plants by engine, the controllers by
:attr:`controllers.base.Controller.kernel_family`. The families go to a pool of spawned
processes. ``scripts/setup.sh`` runs ``snake-mj compile`` for the whole catalogue once, so that
the README's first run starts from a filled cache.

The loop's compiled blocks (:mod:`snake_mj.blocks`: plant and law in one kernel) compile in a
third part, ``block``, after the other two: a run with both on their compiled kernels, long
enough to reach a block (the periods between two logged samples); the plant's and the
controller's own kernels are then in the cache already, so only the block kernel compiles. The
learned policies' blocks, which no catalogue scenario runs, are warmed on a shipped policy file,
and the studies' own configurations by ``extra`` block jobs, which ``snake-mj compile`` without
scenario names adds: the engine cross-check's gait in the channel, whose blocks took 12.4 s to
compile in a first ``snake-mj crosscheck``. The extra jobs' blocks are told apart by robot kind,
engine and law family, as the catalogue's are: the friction law and the matched assumptions are
run-time values of the kernels' arguments, not their types.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from snake_mj.scenarios import ENGINES

PARTS = ("plant", "loop", "block")
"""``plant``: the plant's kernels (controller on numpy); ``loop``: the controller's and the loop's
(plant on numpy); ``block``: the compiled block of the two (both compiled, after the others)."""


@dataclass(frozen=True)
class Job:
    """One warm-up run: a scenario (with ``--set`` overrides) on one engine, compiling one part's kernels."""

    scenario: str
    engine: str
    part: str
    overrides: tuple[str, ...] = ()
    """Overrides of the scenario (a friction law, a link count: what a bench case sets)."""
    matched: bool = False
    """The analytic engine at MuJoCo's assumptions (:func:`snake_mj.build.matched_assumptions`), as
    the engine cross-check runs a case."""


def _family(sc: Any, engine: str, part: str) -> tuple[int, str]:
    """(rank, name) of a job on scenario ``sc``: jobs of one family share compiled kernels and run
    in one process; rank 0 for the controllers with compiled kernels (the largest compilations:
    C4/C5's alone is 15 s here), 1 for the plants, 2 for the controllers without, so that the big
    ones start first."""
    from snake_mj import build

    if part == "plant":
        return 1, f"plant:{engine}"
    if part == "block":
        return 3, f"block:{engine}"
    cls = build.controller_class(sc.controller_kind)
    return (0, f"controller:{cls.kernel_family}") if cls.kernel_family else (2, f"controller:{cls.kind}")


def plan(scenarios: Iterable[str] | None = None, engines: Iterable[str] = ENGINES,
         extra: Iterable[Job] = ()) -> list[list[Job]]:
    """The warm-up jobs of ``scenarios`` (default: the catalogue) on ``engines``, grouped into
    families (in the order of :func:`_family`'s rank, then of the catalogue). One job per robot
    kind and engine (plants) and per robot kind and controller kind (the rest): the others would
    compile nothing new. ``extra``: block jobs of configurations beyond the scenarios (a study's
    overrides), each kept when its robot kind, engine and law family have no block job yet."""
    from snake_mj.scenarios import catalog_names, load

    names = list(scenarios) if scenarios is not None else catalog_names()
    engines = list(engines)
    for e in engines:
        if e not in ENGINES:
            raise ValueError(f"engine {e!r}: must be one of {ENGINES}")
    seen: set[tuple[Any, ...]] = set()
    families: dict[tuple[int, str], list[Job]] = {}

    def add(job: Job, sc: Any) -> None:
        key = _kernel_set(sc, job.engine, job.part)
        if key is not None and key not in seen:
            seen.add(key)
            families.setdefault(_family(sc, job.engine, job.part), []).append(job)

    for name in names:
        sc = load(name)
        for engine in engines:
            for part in PARTS:
                add(Job(name, engine, part), sc)
    if scenarios is None:
        for job in _policy_jobs(names, engines):
            families.setdefault((3, f"block:{job.engine}"), []).append(job)
    for job in extra:
        if job.part != "block":
            raise ValueError(f"extra warm-up job {job}: only block jobs (part = 'block') are extra")
        if job.engine in engines:
            add(job, load(job.scenario, list(job.overrides)))
    return [families[k] for k in sorted(families, key=lambda k: k[0])]  # stable: catalogue order within a rank


def _kernel_set(sc: Any, engine: str, part: str) -> tuple[Any, ...] | None:
    """What a job of ``part`` on scenario ``sc`` and ``engine`` compiles, as a key: two jobs with one
    key compile the same kernels. None when the job compiles nothing (an engine the scenario does
    not run on; a block for a controller without a compiled law)."""
    if engine not in sc["engines"] or (part == "block" and not _may_block(sc)):
        return None
    return {"plant": (sc.robot_kind, engine, part), "loop": (sc.robot_kind, sc.controller_kind, part),
            # the block kernel compiles once per law family (C1-C3 share theirs) on each engine
            "block": (sc.robot_kind, engine, _law_family(sc), part)}[part]


def _policy_jobs(names: list[str], engines: list[str]) -> list[Job]:
    """The learned policies' blocks (their held torques, law family ``"held"``), which no catalogue
    scenario runs: one warm-up per robot kind a policy runs on and engine, on the first catalogue
    scenario of that kind, with any shipped policy file (a block never evaluates the network, and
    the shipped policies share one observation size at n = 10); none without a shipped policy."""
    from snake_mj import build
    from snake_mj.scenarios import catalog_dir, load
    from snake_mj.scenarios.gains import toml_value

    files = sorted((catalog_dir() / "policies").glob("*/*.npz"))
    if not files:
        return []
    over = ('controller.kind="policy"', f"controller.path={toml_value(str(files[0]))}")
    first: dict[str, Any] = {}  # robot kind → its first catalogue scenario
    for sc in map(load, names):
        first.setdefault(sc.robot_kind, sc)
    return [Job(first[kind].name, e, "block", over) for kind in build.controller_class("policy").robot_kinds
            if kind in first for e in engines if e in first[kind]["engines"]]


def _law_family(sc: Any) -> str:
    """The scenario's controller's compiled-kernel family (its own kind when it has none)."""
    from snake_mj import build

    cls = build.controller_class(sc.controller_kind)
    return cls.kernel_family or cls.kind


def _may_block(sc: Any) -> bool:
    """Whether the scenario's controller offers a compiled law at all (whether a block runs also
    depends on its plant: the warm-up run finds out)."""
    from controllers.base import Controller
    from snake_mj import build

    return build.controller_class(sc.controller_kind).compiled_law is not Controller.compiled_law


def run_job(job: Job) -> dict[str, Any]:
    """Run one warm-up job in this process; returns its row (seconds, the kernels it compiled,
    or its error: a failing job never stops the others)."""
    import warnings

    from numba.core import event

    from snake_mj import build
    from snake_mj.runner import Assembly, run_loop
    from snake_mj.scenarios import load

    row: dict[str, Any] = {"scenario": job.scenario, "engine": job.engine, "part": job.part, "compiled": []}
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings(), event.install_recorder("numba:compile") as rec:
            warnings.simplefilter("ignore")
            cfg = build.run_config(load(job.scenario, list(job.overrides)))
            dt = cfg.control_dt_s
            periods = round(cfg.log_dt_s / dt) + 2 if job.part == "block" else 2  # a block: past the first log
            over = list(job.overrides) + [f"duration_s={periods * dt!r}"]
            sc, sc_np = load(job.scenario, over), load(job.scenario, over + ["kernels=numpy"])
            if job.matched:
                sc, sc_np = build.matched_assumptions(sc), build.matched_assumptions(sc_np)
            compiled, reference = {"plant": (sc, sc_np), "loop": (sc_np, sc), "block": (sc, sc)}[job.part]
            # assembled by parts: the warmed part from the compiled scenario, the other from the numpy one
            # (build.assemble would build, and compile, both from one scenario)
            run_loop(Assembly(build.make_plant(compiled, job.engine), build.make_controller(reference),
                              build.make_task(sc), build.run_config(sc), build.run_info(sc, job.engine),
                              build.make_perturbation(sc)))
        row["compiled"] = sorted({ev.data["dispatcher"].py_func.__qualname__ for _, ev in rec.buffer
                                  if ev.is_start})
        row["status"] = "ok"
    except Exception as e:  # reported, and the other jobs go on
        row.update(status="failed", error=f"{type(e).__name__}: {e}")
    row["seconds"] = time.perf_counter() - t0
    return row


def _run_family(jobs: list[Job]) -> list[dict[str, Any]]:
    return [run_job(j) for j in jobs]


def warm(scenarios: Iterable[str] | None = None, engines: Iterable[str] = ENGINES,
         workers: int | None = None, quiet: bool = False, extra: Iterable[Job] = ()) -> list[dict[str, Any]]:
    """Compile the kernels of ``scenarios`` on ``engines`` (and of the ``extra`` block jobs:
    :func:`plan`) into numba's cache, one family per
    process, ``workers`` processes at a time (default: the CPU count, at most one per family),
    with a progress bar of the jobs on a terminal unless ``quiet`` (:mod:`snake_mj.parallel.progress`).
    Returns one row per job (see :func:`run_job`), in :func:`plan`'s order. Raises ValueError for a
    bad ``workers`` or engine, before any work."""
    from snake_mj.parallel.progress import Progress

    if workers is not None and workers < 1:
        raise ValueError(f"workers = {workers!r}: must be at least 1")
    families = plan(scenarios, engines, extra)
    if not families:
        return []
    # the blocks after the rest: their runs then load the plants' and the controllers' kernels (one
    # pool for both phases: a spawned worker's start-up, its imports, is paid once)
    phases = [[f for f in families if f[0].part != "block"], [f for f in families if f[0].part == "block"]]
    rows: list[dict[str, Any]] = []
    n = min(workers or os.cpu_count() or 1, max(len(p) for p in phases))
    with Progress(sum(len(f) for f in families), "compile", quiet) as tick:
        if n == 1:
            return [tick(run_job(j)) for phase in phases for f in phase for j in f]
        with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn")) as pool:
            for phase in phases:
                futures = [pool.submit(_run_family, f) for f in phase]
                for done in as_completed(futures):  # a family's rows as soon as it finishes
                    for r in done.result():
                        tick(r)
                rows += [r for f in futures for r in f.result()]
    return rows


__all__ = ["Job", "PARTS", "plan", "run_job", "warm"]
