"""``snake-mj tune``: a controller's gains tuned on a benchmark task with Optuna (the only Optuna import).

One study per (task, controller, engine):

- **Space**: the controller's own declaration (:mod:`snake_mj.experiments.search_space`: the book's gains
  ×/÷ 10 (``--factor``) on a log scale, tightened by the law's stability bounds; ``--space``
  replaces a key's).
  Keys that follow from the tuned ones (C5's Γ) are derived per trial (``derived_gains``).
- **Objective**: the task's score (:mod:`snake_mj.experiments.score`), the mean over the tuning seeds
  1000…1000+S−1 (:data:`SEED_BASE`; the board evaluates on 0…S−1, so the two never share a seed),
  each run ``--duration`` seconds long (default 30 s; the board's default is 60 s), built as a
  board run is (:class:`snake_mj.experiments.leaderboard.BoardJob`, the task's scenario with the trial's gains).
  The book's gains are trial 0 of a new study (when they lie in the space).
- **Failures are results**: a trial whose gains the controller rejects or that break a stability
  condition checked before running (``stability_violations``: TDC's (3.9), (3.22), the joint PD's
  kd_t·Te·λmax < 2) scores 0 with its reason, unrun; a run that diverges, stalls or fails scores 0
  (the task's rule). The margins a controller logs (``stability_metrics``) are recorded per seed.
- **Trials enqueued first**: the book's gains (trial 0), then a documented hand-tune where one
  exists (:func:`snake_mj.scenarios.gains.hand_path`), each when it lies in the space.
- **Sampler**: the first :data:`STARTUP_TRIALS` sampled trials are a scrambled Sobol sequence
  (Optuna's QMC sampler), then TPE (multivariate, constant liar). Both are seeded from ``--seed``
  and the study's name (task, controller, engine), TPE also with the number of finished trials:
  the same seed gives the same trials, a resumed study the same ones as an uninterrupted run, and
  two studies of one controller start from different points (with one seed sequence for all,
  the same random start-up candidate won several studies).
- **Pruner**: after each seed a trial reports its running mean; it is stopped (PRUNED) when that
  lies below the lower quartile of the finished trials at the same seed, or is 0 (its first seeds
  failed) where a finished trial scored above 0 (after :data:`PRUNE_STARTUP` finished trials).
- **Parallelism**: trials run in batches of ``--workers`` (Ray: the cluster's CPUs), seed by seed:
  each seed of a batch is one :mod:`snake_mj.parallel.executor` map, one run per trial in parallel. The
  batch size is part of what makes a study: the same seed and workers give the same trials.
- **Storage**: an SQLAlchemy URL, by default ``sqlite:///OUT/study.db``; a rerun resumes. Finished
  trials stay. A trial left RUNNING by a driver that died (killed mid-trial) is marked FAIL and its
  parameters enqueued again (Optuna's ``RetryHeartbeatStaleTrialCallback``, at most
  :data:`MAX_RETRY` times): at once when that driver ran on this host and its process is gone,
  else when its heartbeat (every :data:`HEARTBEAT_S` s) is older than :data:`GRACE_S` s. Several
  drivers may share one study (e.g. on PostgreSQL); each runs until the study has ``--trials``
  finished trials, so together they may finish a few more.
- **Output** in OUT: ``tune.json`` (every trial: params, derived keys, value, state, per-seed scores
  and reasons; the best; the space; the budget; provenance), ``optimization_history.png``,
  ``param_importances.png`` (PED-ANOVA, Optuna's default: no scikit-learn), ``param_slices.png``,
  ``runs/trial-NNNN/seedS/`` (run folders without figures), and the best gains as a gains file
  ``<controller>-<engine>.toml`` (:mod:`snake_mj.scenarios.gains`; written by
  :mod:`snake_mj.experiments.tune_output`), copied to ``snake_mj/scenarios/tuned/<task>/`` with
  ``--write-tuned``, its header naming the budget and the
  commit that made it.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.experiments.search_space import DEFAULT_FACTOR, Dimension
from snake_mj.tunable import Tunable

TUNE_VERSION = 2
"""Version of ``tune.json`` and of how a study searches (2: Sobol start-up seeded per study, the
hand-tunes enqueued; 1: TPE's random start-up from one seed sequence)."""
STARTUP_TRIALS = 12
"""Sampled trials drawn from the scrambled Sobol sequence before TPE takes over (TPE's own
default start-up is 10 random trials; Sobol points cover the box more evenly)."""
SEED_BASE = 1000
"""The first tuning seed (the board's seeds are 0…S−1)."""
DEFAULT_DURATION_S = 30.0
"""Simulated seconds of a tuning run (the board's default run is 60 s)."""
HEARTBEAT_S = 10
"""Seconds between two heartbeats of a trial in flight."""
GRACE_S = 30
"""A running trial whose last heartbeat is older than this is stale (its driver died)."""
MAX_RETRY = 3
"""How often a stale trial's parameters are run again."""
PRUNE_STARTUP = 5
"""Finished trials before any pruning."""
PRUNE_PERCENTILE = 25.0
"""A trial whose running mean lies below this percentile of the finished trials' is pruned."""
OPTUNA_INSTALL = "pip install -e '.[tune]'"


@dataclass(frozen=True)
class TuneSettings:
    """What ``snake-mj tune`` was asked (the CLI's flags; see the module docstring)."""

    task: str
    controller: str
    engine: str
    trials: int = 40
    seeds: int = 2
    duration_s: float = DEFAULT_DURATION_S
    seed: int = 0
    storage: str | None = None
    study: str | None = None
    space: dict[str, Tunable] = field(default_factory=dict)
    factor: float = DEFAULT_FACTOR
    executor: str = "local"
    workers: int | None = 1
    address: str | None = None
    out: Path | None = None
    write_tuned: bool = False
    figures: bool = False
    quiet: bool = True


def _optuna():
    try:
        import optuna
    except ImportError as e:
        raise ScenarioError("snake-mj tune", f"Optuna is not installed ({e}); install the extra: "
                            f"{OPTUNA_INSTALL}") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    # ask/tell with heartbeats: this module records them itself (_Heartbeat)
    warnings.filterwarnings("ignore", message="Heartbeat of storage is supposed to be used with Study.optimize")
    return optuna


class _Problem:
    """The task, controller and space of one study, and how a trial's gains become runs."""

    def __init__(self, s: TuneSettings) -> None:
        from snake_mj import build
        from snake_mj.experiments.leaderboard import resolve_controllers
        from snake_mj.experiments.search_space import resolve
        from snake_mj.experiments.tasks import load_task

        for flag, v in (("--trials", s.trials), ("--seeds", s.seeds)):
            if v < 1:
                raise ScenarioError(flag, f"{v}: at least 1")
        if s.seed < 0:
            raise ScenarioError("--seed", f"{s.seed}: must be >= 0")
        self.s, self.task = s, load_task(s.task)
        entered = resolve_controllers([s.controller], self.task.robot_kind)
        if not entered:
            raise ScenarioError("--controller", f"{s.controller!r} does not drive the {self.task.robot_kind} robot of "
                                f"{self.task.name}")
        self.label, self.kind = entered[0]
        self.seeds = [SEED_BASE + i for i in range(s.seeds)]
        sc = self.scenario(self.seeds[0], [])
        if s.engine not in sc["engines"]:
            raise ScenarioError("--engine", f"{s.engine!r}: {self.task.name} runs on {sc['engines']}")
        self.cls = build.controller_class(self.kind)
        self.book = {k: v for k, v in sc["controller"].items() if k != "kind"}
        self.space: dict[str, Dimension] = resolve(self.cls, build.make_context(sc), self.book,
                                                   s.space, s.factor)

    def hand(self) -> dict[str, float] | None:
        """The documented hand-tune of this (task, controller, engine) as a trial's params (the
        book's value for a searched key it does not set), or None: none documented, or outside
        the space."""
        from snake_mj.scenarios.gains import hand_path, read

        path = hand_path(self.task.name, self.kind, self.s.engine)
        if not path.is_file():
            return None
        values = {**{k: self.book[k] for k in self.space}, **read(path, self.kind, "hand-tune")}
        if not all(k in values and d.contains(values[k]) for k, d in self.space.items()):
            return None
        return {k: float(values[k]) for k in self.space}

    def scenario(self, seed: int, gains: list[str]):
        from snake_mj.scenarios import load

        return load(self.task.base, list(self.task.overrides) + [f"controller.kind={self.kind!r}", f"seed={seed}",
                                                                 f"duration_s={self.s.duration_s!r}", *gains])

    def gains(self, params: dict[str, float]) -> dict[str, Any]:
        """The trial's ``[controller]`` values: its params and the keys derived from them."""
        return {**params, **self.cls.derived_gains(self.book, params)}

    def precheck(self, gains: list[str]) -> str:
        """'' or why these gains are a failure without running (rejected, a stability condition broken)."""
        from snake_mj import build
        from snake_mj.errors import ParameterError

        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ctrl = build.make_controller(self.scenario(self.seeds[0], gains))
        except (ScenarioError, ParameterError, ValueError) as e:
            return f"rejected: {e}"
        return "; ".join(ctrl.stability_violations())

    def settings(self) -> dict[str, Any]:
        """What a study is about: a resumed study must match it."""
        return {"version": TUNE_VERSION, "task": self.task.name, "controller": self.kind, "engine": self.s.engine,
                "seeds": self.seeds, "duration_s": self.s.duration_s, "seed": self.s.seed,
                "space": {k: d.as_dict() for k, d in self.space.items()}}


class _Heartbeat:
    """Records the heartbeat of the trials in flight every :data:`HEARTBEAT_S` s (a daemon thread)."""

    def __init__(self, storage: Any) -> None:
        self.storage, self.ids = storage, set()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        threading.Thread(target=self._loop, daemon=True).start()

    def add(self, trial_id: int) -> None:
        with self._lock:
            self.ids.add(trial_id)
        self.storage.record_heartbeat(trial_id)

    def discard(self, trial_id: int) -> None:
        with self._lock:
            self.ids.discard(trial_id)

    def _loop(self) -> None:
        while not self._stop.wait(HEARTBEAT_S):
            with self._lock:
                ids = list(self.ids)
            for i in ids:
                try:
                    self.storage.record_heartbeat(i)
                except Exception:  # the next beat retries; a trial finished meanwhile has none to record
                    pass

    def stop(self) -> None:
        self._stop.set()


def _alive(pid: Any) -> bool:
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, TypeError, ValueError):
        return True
    return True


def _retry_dead(optuna, study, storage, retry) -> list[int]:
    """Mark FAIL, and enqueue again, the trials whose driver died; return their numbers."""
    host, dead = socket.gethostname(), []
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        d = t.user_attrs.get("driver") or {}
        if d.get("host") == host and d.get("pid") != os.getpid() and not _alive(d.get("pid")):
            try:
                if storage.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL):
                    retry(study, storage.get_trial(t._trial_id))
                    dead.append(t.number)
            except optuna.exceptions.UpdateFinishedTrialError:
                pass  # another driver got there first
    optuna.storages.fail_stale_trials(study)  # other hosts' dead drivers: their heartbeat is stale
    return dead


def _make_pruner(optuna):
    class _Pruner(optuna.pruners.BasePruner):
        """The lower-quartile rule, and a trial at 0 where a finished one scored above 0."""

        def __init__(self) -> None:
            # Optuna's percentile is the share kept ("the top p %"): keeping the top 75 % prunes
            # below the lower quartile
            self.inner = optuna.pruners.PercentilePruner(100.0 - PRUNE_PERCENTILE, n_startup_trials=PRUNE_STARTUP,
                                                         n_warmup_steps=0)

        def prune(self, study, trial) -> bool:
            if self.inner.prune(study, trial):
                return True
            step = trial.last_step
            if step is None or trial.intermediate_values[step] > 0:
                return False
            done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
            return len(done) >= PRUNE_STARTUP and any((t.intermediate_values.get(step) or 0) > 0 for t in done)

    return _Pruner()


def _sampled(study, optuna) -> int:
    """Trials the samplers drew so far (not the enqueued ones: the book's and the hand-tune)."""
    return sum(not (t.user_attrs.get("book") or t.user_attrs.get("hand") or t.system_attrs.get("fixed_params"))
               for t in study.get_trials(deepcopy=False))


def _study_seed(seed: int, name: str) -> int:
    """The seed of one study's samplers: ``--seed`` and the study's name."""
    import zlib

    return (seed * 1_000_003 + zlib.crc32(name.encode())) % 2**32


def _sampler(optuna, seed: int, name: str, sampled: int, finished: int):
    """Sobol for the first :data:`STARTUP_TRIALS` sampled trials (the sequence continues across
    batches: Optuna's QMC sampler numbers its points by the study's trials of its seed), then TPE."""
    base = _study_seed(seed, name)
    if sampled < STARTUP_TRIALS:
        return optuna.samplers.QMCSampler(qmc_type="sobol", scramble=True, seed=base, warn_independent_sampling=False)
    return optuna.samplers.TPESampler(seed=(base + finished) % 2**32, multivariate=True, constant_liar=True,
                                      n_startup_trials=0)


def _method(s: TuneSettings) -> dict[str, str]:
    """How this tuner searches, as ``tune.json`` states it."""
    return {"version": TUNE_VERSION,
            "sampler": f"{STARTUP_TRIALS} scrambled Sobol points, then TPE (multivariate, constant liar); seeded with "
                       f"--seed {s.seed} and the study's name (TPE also with the number of finished trials)",
            "enqueued": "the book's gains, then a documented hand-tune where one exists",
            "pruner": f"below the {PRUNE_PERCENTILE:g}th percentile, or 0 where a finished trial scored > 0, after "
                      f"{PRUNE_STARTUP} finished trials"}


def run(s: TuneSettings, log: Callable[[str], None] = lambda line: None) -> dict[str, Any]:
    """Run (or resume) a study; write its outputs; return ``tune.json``'s content.

    Raises:
        ScenarioError: bad settings or space (before any run), a resumed study made otherwise.
    """
    from snake_mj.experiments.tune_output import redact, write_gains, write_json
    from snake_mj.parallel.executor import check_settings, make_executor
    from snake_mj.scenarios.gains import file_stem

    check_settings(s.executor, s.workers, s.address)
    prob = _Problem(s)
    optuna = _optuna()
    stem = f"{file_stem(prob.kind)}-{s.engine}"
    out = Path(s.out) if s.out else Path("runs") / f"tune-{prob.task.name}-{stem}"
    (out / "runs").mkdir(parents=True, exist_ok=True)
    for stale in (out / "runs").glob("*/.tmp-*"):  # what a killed driver was writing
        shutil.rmtree(stale, ignore_errors=True)
    url = s.storage or f"sqlite:///{(out / 'study.db').resolve()}"
    retry = optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=MAX_RETRY)
    try:
        storage = optuna.storages.RDBStorage(url, heartbeat_interval=HEARTBEAT_S, grace_period=GRACE_S,
                                             heartbeat_stale_trial_callback=retry)
    except Exception as e:  # SQLAlchemy's errors for a bad URL or an unreachable database
        raise ScenarioError(f"--storage {url}", f"cannot open the study's storage ({type(e).__name__}: {e})") from None
    name = s.study or f"{prob.task.name}-{stem}"
    study = optuna.create_study(study_name=name, storage=storage, direction="maximize", load_if_exists=True,
                                pruner=_make_pruner(optuna))
    want = prob.settings()
    have = study.user_attrs.get("settings")
    if have is None:
        study.set_user_attr("settings", want)
        book = {k: prob.book[k] for k in prob.space}
        if all(d.contains(book[k]) for k, d in prob.space.items()):
            study.enqueue_trial({k: float(v) for k, v in book.items()}, user_attrs={"book": True})
        hand = prob.hand()
        if hand is not None:
            study.enqueue_trial(hand, user_attrs={"hand": True})
    elif have != json.loads(json.dumps(want)):
        was = {k: have.get(k) for k in want if have.get(k) != json.loads(json.dumps(want[k]))}
        raise ScenarioError(f"--study {name}", f"the study in {redact(url)} was made with other settings {was}; resume "
                            "it with the same ones or start another (--out or --study)")
    dead = _retry_dead(optuna, study, storage, retry)
    if dead:
        log(f"trials {dead} were left running by a driver that died: failed, and enqueued again")
    t0, runs = time.perf_counter(), 0
    beat = _Heartbeat(storage)
    done = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    try:
        with make_executor(s.executor, s.workers, s.address, [prob.kind]) as ex:
            batch_size = ex.workers
            while (n := len(study.get_trials(deepcopy=False, states=done))) < s.trials:
                _retry_dead(optuna, study, storage, retry)
                study.sampler = _sampler(optuna, s.seed, name, _sampled(study, optuna), n)
                batch = [study.ask() for _ in range(min(ex.workers, s.trials - n))]
                runs += _evaluate(optuna, study, batch, prob, ex, beat, out, log)
                write_json(study, prob, out, url, name, time.perf_counter() - t0, runs, batch_size, _method(s))
    except BaseException:  # interrupted: the trials in flight are failed now and enqueued again
        for tid in list(beat.ids):
            try:
                if storage.set_trial_state_values(tid, optuna.trial.TrialState.FAIL):
                    retry(study, storage.get_trial(tid))
            except Exception:
                pass
        raise
    finally:
        beat.stop()
    result = write_json(study, prob, out, url, name, time.perf_counter() - t0, runs, batch_size, _method(s))
    result["out"] = str(out)
    result["figures"] = _figures(optuna, study, out)
    best = result["best"]
    if best is not None:
        result["tuned_file"] = str(write_gains(prob, best, result, out / f"{stem}.toml"))
        if s.write_tuned:
            from snake_mj.scenarios.gains import tuned_path

            dest = tuned_path(prob.task.name, prob.kind, s.engine)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(out / f"{stem}.toml", dest)
            result["tuned_file_shipped"] = str(dest)
    (out / "tune.json").write_text(json.dumps(result, indent=2, ensure_ascii=False, default=str))
    return result


def _evaluate(optuna, study, batch: list, prob: _Problem, ex, beat: _Heartbeat, out: Path,
              log: Callable[[str], None]) -> int:
    """Run one batch of trials seed by seed, report, prune, tell; return the number of runs."""
    from snake_mj.experiments.leaderboard import BoardJob, run_job
    from snake_mj.scenarios.gains import overrides

    alive, runs = [], 0
    for tr in batch:
        tr.set_user_attr("driver", {"host": socket.gethostname(), "pid": os.getpid()})
        beat.add(tr._trial_id)
        params = {k: tr.suggest_float(k, d.lo, d.hi, log=d.log) for k, d in prob.space.items()}
        gains = prob.gains(params)
        tr.set_user_attr("derived", {k: v for k, v in gains.items() if k not in params})
        over = overrides(gains)
        why = prob.precheck(over)
        if why:
            tr.set_user_attr("failure", why)
            _tell(optuna, study, tr, beat, 0.0, {}, log, prob)
            continue
        alive.append({"trial": tr, "gains": tuple(over), "t0": time.perf_counter(), "seeds": {}})
    for step, seed in enumerate(prob.seeds):
        if not alive:
            break
        jobs = [BoardJob(prob.task, prob.label, prob.kind, prob.s.engine, seed, prob.s.duration_s,
                         str(out / "runs" / f"trial-{a['trial'].number:04d}" / f"seed{seed}"), a["gains"],
                         prob.s.figures) for a in alive]
        rows = ex.map(run_job, jobs, [j.out_dir for j in jobs])
        runs += len(jobs)
        still = []
        for a, job, row in zip(alive, jobs, rows, strict=True):
            a["seeds"][str(seed)] = _seed_record(row, job.out_dir, prob.cls.stability_metrics)
            tr = a["trial"]
            mean = sum(r["score"] for r in a["seeds"].values()) / len(a["seeds"])
            tr.report(mean, step)
            if step < len(prob.seeds) - 1 and tr.should_prune():
                tr.set_user_attr("wall_s", time.perf_counter() - a["t0"])
                _tell(optuna, study, tr, beat, None, a["seeds"], log, prob)
            else:
                still.append(a)
        alive = still
    for a in alive:
        a["trial"].set_user_attr("wall_s", time.perf_counter() - a["t0"])
        mean = sum(r["score"] for r in a["seeds"].values()) / len(a["seeds"])
        _tell(optuna, study, a["trial"], beat, mean, a["seeds"], log, prob)
    return runs


def _seed_record(row: dict[str, Any], out_dir: str, margin_keys: tuple[str, ...]) -> dict[str, Any]:
    """One seed's score, success, reason and the controller's stability margins."""
    rec = {"score": float(row.get("score") or 0.0), "success": bool(row.get("success")),
           "status": row.get("status", "failed"), "why": row.get("why") or row.get("reason") or ""}
    mpath = Path(out_dir) / "metrics.json"
    if margin_keys and mpath.is_file():
        m = json.loads(mpath.read_text())
        rec["margins"] = {k: m.get(k) for k in margin_keys}
    return rec


def _tell(optuna, study, tr, beat: _Heartbeat, value: float | None, seeds: dict, log, prob: _Problem) -> None:
    tr.set_user_attr("seeds", seeds)
    if value is None:
        study.tell(tr, state=optuna.trial.TrialState.PRUNED)
    else:
        study.tell(tr, value)
    beat.discard(tr._trial_id)
    what = "pruned" if value is None else f"{value:.3f}"
    per = ", ".join(f"{k}: {r['score']:.3f}" for k, r in seeds.items())
    fail = tr.user_attrs.get("failure")
    log(f"trial {tr.number:3d} {what:>7}  [{per or fail or ''}]  "
        + " ".join(f"{k}={v:.4g}" for k, v in tr.params.items()))


def _figures(optuna, study, out: Path) -> dict[str, dict[str, Any]]:
    from snake_mj.outputs.figures import tune_figures

    vis = optuna.visualization.matplotlib
    return tune_figures({"optimization_history": lambda: vis.plot_optimization_history(study),
                         "param_importances": lambda: vis.plot_param_importances(study),
                         "param_slices": lambda: vis.plot_slice(study)}, out)


__all__ = ["DEFAULT_DURATION_S", "SEED_BASE", "TUNE_VERSION", "TuneSettings", "run"]
