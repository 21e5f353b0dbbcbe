"""One results page per kind of result folder (:mod:`snake_mj.report` finds them and calls these).

Each renderer reads the files its writer made (the formats of :mod:`snake_mj.experiments.study`,
:mod:`snake_mj.experiments.leaderboard`, :mod:`snake_mj.experiments.crosscheck`, :mod:`snake_mj.experiments.bench`,
:mod:`snake_mj.experiments.sweep`, the tuning command's ``tune.json`` and :mod:`snake_mj.outputs.runfolder`) and fills
a :class:`~snake_mj.report.markdown.Page`. Keys are read with ``.get``: a file written before a field
existed still gives a page, saying what it does not record.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from snake_mj.experiments.claims import DIRECTION_MARGIN, OUTCOMES, SIZE_BAND, rules_lines
from snake_mj.experiments.study import TABLE_KEYS
from snake_mj.report.markdown import Page, badge, fmt, provenance_lines, short_commit, table

STUDY_COLUMNS = TABLE_KEYS
"""The chapter table's columns for a claims.json that does not name its own (the study's)."""


def _stamp(page: Page, prov: dict[str, Any] | None) -> None:
    page.commit, page.date = short_commit(prov), (prov or {}).get("date") or ""


def _status(row: dict[str, Any]) -> str:
    """A run's status badge: completed, stalled (completed without the task's progress or the gait,
    with why: it decides no claim), diverged or failed (with the reason)."""
    s = row.get("status", "?")
    if s == "completed" and row.get("stalled"):
        word, _, why = row["stalled"].partition(": ")
        return badge(word, why)
    return badge(s, row.get("reason") or "") if s != "completed" else badge(s)


def measured_text(claim: dict[str, Any], engine: str) -> str:
    """A claim's measured figure on one engine, as the rule reads it (relative change, ratio to the
    stated value, ratio of two runs, or the value), or the reason it is not applicable."""
    m = (claim.get("measured") or {}).get(engine) or {}
    if "relative" in m:
        return f"{m['relative']:+.0%}"
    if "ratio_to_stated" in m:
        return f"{m['ratio_to_stated']:.2f}× stated"
    if "ratio" in m:
        return f"ratio {m['ratio']:.2f}"
    if m:
        return fmt(next(iter(m.values())))
    return (claim.get("reason") or {}).get(engine, "")


def _outcome(claim: dict[str, Any], engine: str) -> str:
    """The claim's headline category on one engine; a claims.json without readings (format 1): its verdict."""
    return (claim.get("outcome") or {}).get(engine) or (claim.get("verdict") or {}).get(engine, "not applicable")


def headline_counts(d: dict[str, Any], engines: list[str], origin: str = "book") -> dict[str, dict[str, int]]:
    """Claims per outcome and engine: the file's ``headline`` (``headline_project``), or counted from the
    claims of a file that predates it (every claim is then the book's)."""
    key = "headline" if origin == "book" else "headline_project"
    if isinstance(d.get(key), dict):
        return d[key]
    claims = [c for c in d.get("claims") or [] if c.get("origin", "book") == origin]
    if not claims:
        return {}
    return {e: {o: sum(1 for c in claims if _outcome(c, e) == o) for o in OUTCOMES} for e in engines}


def _summary_text(claim: dict[str, Any], engine: str) -> str:
    s = (claim.get("summary") or {}).get(engine)
    return s if s else "no readings recorded"


def _reading_link(claim: dict[str, Any]) -> str:
    """A link to the figure reading a claim tests, on the site's readings page."""
    r = claim.get("reading")
    return f" ([reading `{r}`](../readings.md#{r.replace('.', '')}))" if r else ""


def _equilibrium(d: dict[str, Any], engines: list[str], page: Page) -> None:
    """The velocity loops' moving equilibrium, ṽ_t = −λ̇/K, against the measured ṽ_t, per run."""
    rows = []
    for r in d.get("runs", []):
        m = r.get("metrics") or {}
        eq, vt = m.get("vt_error_at_equilibrium_mps"), m.get("mean_vt_error_mps")
        if eq is None or vt is None or r.get("engine") not in engines:
            continue
        rows.append([r.get("label"), r.get("engine"), fmt(m.get("mean_gait_frequency_radps")), fmt(eq), fmt(vt),
                     fmt(vt / eq if eq else None), fmt(m.get("mean_vt_over_vref"))])
    if rows:
        page.add("## The speed loops' moving equilibrium", "", "Every velocity loop of the book drives λ̇ + K ṽ_t to "
                 "zero (C1 and C8's u_λ, eqs. 1.45 and 6.33; SMC to ARTDC's σ₂; C6, C7 and C9's F_{n+1}), so while "
                 "the gait runs at λ̇ the speed error settles at ṽ_t = −λ̇/K, not at 0: a law of these cannot track "
                 "v_ref exactly. Measured after settling:", "", *table(
                     ["run", "engine", "mean λ̇ [rad/s]", "−λ̇/K [m/s]", "mean ṽ_t [m/s]", "ṽ_t / (−λ̇/K)",
                      "v_t / v_ref"], rows))


def study(src: Path, d: dict[str, Any], page: Page) -> None:
    """A chapter study (``claims.json``): the headline counts per engine, the verdicts with their
    values and readings, the runs, the overlaid figures."""
    engines = d.get("engines") or sorted({r.get("engine") for r in d.get("runs", [])})
    prov = d.get("provenance")
    _stamp(page, prov)
    dur = d.get("duration_s")
    page.add(f"Book: {d.get('book') or '–'}. Engines: {', '.join(engines)}. Duration per run: "
             f"{'each scenario’s own' if dur is None else f'{dur:g} s'}. Wall time: {fmt(d.get('wall_time_s'))} s.", "")
    claims = d.get("claims") or []
    book, own = headline_counts(d, engines), headline_counts(d, engines, "project")
    if book or own:
        rows = [[f"**{e}**", *(badge(o, str(book[e].get(o, 0))) for o in OUTCOMES)] for e in engines if e in book]
        rows += [[f"{e}, the project's own questions", *(badge(o, str(own[e].get(o, 0))) for o in OUTCOMES)]
                 for e in engines if e in own]
        page.add("## Headline", "", "The book's claims by outcome on each engine. A claim one of its readings flips "
                 "counts as *depends on reading*, whatever its own verdict; a claim on a run that did not complete or "
                 "stalled is *not applicable* (the runs' table below says which).", "",
                 *table(["engine", *OUTCOMES], rows))
    page.add(*provenance_lines(prov))
    rules = d.get("rules") or {}
    if claims:
        band = tuple(rules.get("size_band") or SIZE_BAND)
        margin = rules.get("direction_margin") or DIRECTION_MARGIN
        page.add("## Claims", "", *rules_lines(margin, band))
        rows = []
        for c in claims:
            verdicts = " ".join(badge((c.get("verdict") or {}).get(e, "?"), measured_text(c, e), e) for e in engines)
            summary = "<br>".join(f"{e}: {_summary_text(c, e)}" for e in engines)
            own_q = " *(the project's question, not the book's)*" if c.get("origin") == "project" else ""
            rows.append([f"`{c.get('id')}`: {c.get('text', '')}{own_q}", c.get("rule_text", ""), verdicts, summary])
        page.add(*table(["claim", "rule", "verdict per engine (measured)", "summary"], rows))
        readings = [(c, r) for c in claims for r in c.get("readings") or []]
        if readings:
            page.add("### Verdicts under each reading", "", *table(
                ["claim", "reading", "rule", "verdict per engine (measured)"],
                [[f"`{c.get('id')}`", f"{r.get('name')}" + (f": {r['note']}" if r.get("note") else ""),
                  r.get("rule_text", ""),
                  " ".join(badge((r.get("verdict") or {}).get(e, "?"), measured_text(r, e), e) for e in engines)]
                 for c, r in readings]))
        page.add("### What the book says", "", *[f"- `{c.get('id')}`: {c.get('book', '')}" + _reading_link(c)
                                                 for c in claims], "")
    _equilibrium(d, engines, page)
    cols = [tuple(x) for x in d.get("table") or STUDY_COLUMNS]
    for e in engines:
        runs = [r for r in d.get("runs", []) if r.get("engine") == e]
        rows = [[r.get("label"), _status(r), *(fmt((r.get("metrics") or {}).get(k)) for k, _ in cols)] for r in runs]
        page.add(f"## Runs on {e}", "", *table(["run", "status", *(h for _, h in cols)], rows))
        page.figures(sorted((src / e / "figures").glob("*.png")), e, f"### Figures on {e}, runs overlaid")


def leaderboard(src: Path, d: dict[str, Any], page: Page) -> None:
    """The board (``leaderboard.json``): one cell per controller, task and engine, across tasks, then
    per task what :mod:`snake_mj.experiments.board_text` says (formula, ranked rows with their terms,
    ties, why not, what decided)."""
    from snake_mj.experiments.board_text import (
        across_lines,
        learned_lines,
        reused_note,
        task_lines,
        transfer_lines,
        tuned_lines,
    )

    prov = d.get("provenance")
    _stamp(page, prov)
    page.add(f"{d.get('seeds', '?')} seed(s) × {fmt(d.get('duration_s'))} s per run; engines: "
             f"{', '.join(d.get('engines', []))}; wall time {fmt(d.get('wall_time_s'))} s{reused_note(d)}; format "
             f"v{d.get('version', '?')}. The design of the score: the benchmark page.", "")
    page.add(*provenance_lines(prov))
    rows_in = d.get("rows", [])
    engines = list(d.get("engines", []))
    cols = [(t["name"], e) for t in d.get("tasks", []) for e in d.get("engines", [])
            if any(r["task"] == t["name"] and r["engine"] == e for r in rows_in)]
    ctrls = list(dict.fromkeys(r["controller"] for r in sorted(rows_in, key=lambda r: r["controller"])))
    cells = {(r["controller"], r["task"], r["engine"]): r for r in rows_in}
    out = []
    for c in ctrls:
        line = [c]
        for t, e in cols:
            r = cells.get((c, t, e))
            line.append("–" if r is None else
                        f"{'=' if r.get('tied_with_above') else ''}{r.get('rank', '')}: {fmt(r.get('iqm'))} "
                        f"[{fmt(r.get('iqm_lo'))}, {fmt(r.get('iqm_hi'))}] ({r.get('success_rate', 0):.0%})")
        for e in engines:  # the controller's own compute, mean over the tasks it entered
            us = [(cells[(c, t, e2)].get("metrics") or {}).get("controller_us_per_step") for t, e2 in cols
                  if e2 == e and (c, t, e2) in cells]
            us = [u for u in us if u is not None]
            line.append(f"{sum(us) / len(us):.0f}" if us else "–")
        out.append(line)
    page.add("## The board", "", "Each cell: rank (`=`: tied with the row above, the intervals overlap): the IQM "
             "of the seeds' scores [its 95 % stratified bootstrap interval] (success rate); last columns: the "
             "controller's own compute per control step, mean over its tasks.", "")
    page.add(*table(["controller", *(f"{t} {e}" for t, e in cols), *(f"µs/step {e}" for e in engines)], out))
    if (src / "leaderboard.png").exists():
        page.add(f"![leaderboard]({page.copy(src / 'leaderboard.png')})", "")
    if d.get("across_tasks"):
        page.add("## Across tasks", "", *across_lines(d["across_tasks"]))
        if (src / "performance_profile.png").exists():
            page.add(f"![performance profiles]({page.copy(src / 'performance_profile.png')})", "")
    if d.get("gains") in ("both", "all"):
        page.add("## Tuned against the book's gains", "", *tuned_lines(d))
    if d.get("learned") == "transfer":
        page.add("## Transfer between the engines", "", *transfer_lines(d))
    elif learned_lines(d):
        page.add("## The learned policies against the book's best law", "", *learned_lines(d))
    for t in d.get("tasks", []):
        page.add(f"## {t['name']}", "", t.get("description", ""), "", *task_lines(d, t))


def crosscheck(src: Path, d: dict[str, Any], page: Page) -> None:
    """The cross-check (``crosscheck.json``): the gaps per case with their verdicts, the figures."""
    prov = d.get("provenance")
    _stamp(page, prov)
    dur = d.get("duration_s")
    page.add(f"The `gait` controller in plain joint-PD torque mode on both engines, the analytic model set to "
             f"MuJoCo's assumptions. Duration per case: {'the scenario’s own' if dur is None else f'{dur:g} s'}; "
             f"wall time {fmt(d.get('wall_time_s'))} s; worst max CM gap / distance "
             f"{fmt(d.get('worst_max_cm_gap_ratio'))}.", "")
    page.add(*provenance_lines(prov))
    rows = []
    for name, g in (d.get("cases") or {}).items():
        word = "reported" if g.get("threshold") is None else ("ok" if g.get("passed") else "miss")
        limit = "" if g.get("threshold") is None else f"{fmt(g.get('max_cm_gap_ratio'))} vs ≤ {fmt(g['threshold'])}"
        rows.append([f"`{name}`", " ".join(g.get("overrides") or []) or "–",
                     f"{fmt(g.get('distance_mujoco_m'))} / {fmt(g.get('distance_analytic_m'))}",
                     fmt(g.get("max_cm_gap_ratio")), fmt(g.get("rms_head_angle_gap_rad")),
                     fmt(g.get("forward_speed_ratio")), badge(word, limit)])
    page.add("## Gaps", "", *table(["case", "overrides", "distance MuJoCo / analytic [m]", "max CM gap / distance",
                                     "head-angle RMS gap [rad]", "forward speed analytic / MuJoCo", "verdict"], rows))
    page.figures(sorted((src / "figures").rglob("*.png")), "figures", "## Figures")


def _bench_rows(d: Any) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    if isinstance(d, dict):
        return list(d.get("rows", [])), dict(d.get("startup") or {})
    return list(d), {}


def bench(src: Path, d: Any, page: Page, prov: dict[str, Any] | None) -> None:
    """``snake-mj bench`` (``bench.json``, ``startup.json``, ``provenance.json``, ``scaling.png``)."""
    rows, startup = _bench_rows(d)
    if not startup and (src / "startup.json").exists():
        import json

        startup = json.loads((src / "startup.json").read_text())
    _stamp(page, prov)
    page.add("Only the ratios compare across machines; the rates are this machine's, under its load at the time.", "")
    page.add(*provenance_lines(prov))
    reps = sorted({r["repeats"] for r in rows if (r.get("repeats") or 0) > 1})
    if reps:
        # the memory cases run together show no time (their Memory section says so)
        once = sorted(r["name"] for r in rows if r.get("repeats") == 1 and (r.get("concurrent_cases") or 1) == 1)
        page.add(f"A case's cost is the fastest of its {' or '.join(map(str, reps))} timed loops (and floor "
                 "replays), the same deterministic run each time; `slowest / fastest` says how much the "
                 "machine moved it." + (f" Timed once: {', '.join(f'`{n}`' for n in once)}." if once else ""), "")
    main = [r for r in rows if r.get("group") == "main"]
    page.add("## Cost per control step", "", "The floor: the physics alone, replaying the run's recorded inputs "
             "(MuJoCo: bare `mj_step` calls; analytic: the plant's own compiled step, no controller, no loop). "
             "The targets: every MuJoCo case within 1.5× its floor, analytic C1 within 2×. `in blocks`: the share "
             "of the control periods run in the loop's compiled blocks (plant and law in one call; the "
             "Performance page says which runs have them).", "", *table(
        ["case", "per step [µs]", "floor [µs]", "× floor", "in blocks", "numpy [µs]", "× faster than numpy",
         "solver iterations", "real time ×", "peak RSS [MB]", "status"],
        [[f"`{r.get('name')}`", fmt(r.get("per_step_us")), fmt(r.get("floor_per_step_us")),
          fmt(r.get("ratio_to_floor")), fmt(r.get("block_fraction")), fmt(r.get("numpy_per_step_us")),
          fmt(r.get("ratio_to_numpy")), fmt(r.get("solver_iterations")), fmt(r.get("real_time_factor")),
          fmt(r.get("peak_rss_mb")), _status(_bench_status(r))] for r in main]))
    ctrl = [r for r in rows if r.get("group") == "controllers" or r.get("baseline")]
    if ctrl:
        page.add("## Each controller against C1 (C8 in the channel), same engine, same run", "",
                 "`own`: the controller's `step()` in Python, on every period of an untimed run; `law in block`: "
                 "the law alone as the loop's compiled blocks run it (one compiled call into preallocated "
                 "outputs), on that run's logged states, the fastest of the repeats (target: 5 µs at n = 10).",
                 "", *table(
            ["case", "controller", "per step [µs]", "× floor", "× baseline", "above the floor, × baseline",
             "own [µs]", "law in block [µs]", "in blocks", "solver iterations", "slowest / fastest"],
            [[f"`{r.get('name')}`", r.get("controller", "–"), fmt(r.get("per_step_us")), fmt(r.get("ratio_to_floor")),
              fmt(r.get("ratio_to_baseline")), fmt(r.get("excess_ratio_to_baseline")),
              fmt(r.get("controller_us_per_step")), fmt(r.get("law_us_per_step")), fmt(r.get("block_fraction")),
              fmt(r.get("solver_iterations")), _spread(r)] for r in ctrl]))
    from snake_mj.experiments.bench import scaling_ratios

    scal = scaling_ratios(rows)
    if scal:
        ns = sorted({n for v in scal.values() for n in v})
        page.add("## Scaling in n (cost per step relative to n = 10)", "",
                 *table(["case", *(f"n = {n}" for n in ns)],
                        [[k, *(fmt(v.get(n)) for n in ns)] for k, v in scal.items()]))
    if (src / "scaling.png").exists():
        page.add(f"![scaling]({page.copy(src / 'scaling.png')})", "")
    mem = [r for r in rows if r.get("group") == "memory"]
    if mem:
        together = max(int(r.get("concurrent_cases") or 1) for r in mem)
        note = [f"The memory cases ran {together} at a time, each in a fresh process of its own: a process's "
                "peak memory is its own, and its time, with a neighbour, is not shown.", ""] if together > 1 else []
        page.add("## Memory", "", *note, *table(
            ["case", "peak RSS [MB]", "status"],
            [[f"`{r['name']}`", fmt(r.get("peak_rss_mb")), _status(_bench_status(r))] for r in mem]))
    if startup:
        page.add("## Start-up (fresh process to the first control steps)", "",
                 *table(["numba cache", "seconds"], [[k, fmt(v)] for k, v in startup.items() if k != "provenance"]))


def _spread(row: dict[str, Any]) -> str:
    """The slowest over the fastest of a bench case's timed loops ("–" when it ran once)."""
    times = row.get("per_step_us_all") or []
    return fmt(max(times) / min(times)) if len(times) > 1 and min(times) > 0 else "–"


def _bench_status(r: dict[str, Any]) -> dict[str, Any]:
    return {"status": r.get("status", "?"), "reason": r.get("error", "")}


def executors(src: Path, d: dict[str, Any], page: Page, prov: dict[str, Any] | None) -> None:
    """``scripts/bench_executors.py`` (its ``bench.json``): runs per minute per executor and workers."""
    _stamp(page, prov)
    page.add(*provenance_lines(prov))
    summary = d.get("summary") or {}
    base = (summary.get("local1") or {}).get("runs_per_min_median")
    rows = [[k, fmt(v.get("runs_per_min_median")), fmt(v.get("runs_per_min_best")),
             fmt(v["runs_per_min_median"] / base) if base and v.get("runs_per_min_median") else "–",
             fmt(v.get("executor_start_s_median"))] for k, v in summary.items()]
    page.add(*table(["executor and workers", "runs / min, median", "best", "× local, 1 worker", "start-up [s]"], rows))
    one, folder = d.get("one_run") or {}, d.get("folder") or {}
    costs = [  # what a cluster's throughput depends on (the script's docstring): (what, value, scale, unit)
        ("a run's simulation, in one process", one.get("simulate_s"), 1.0, "s"),
        ("writing its folder with its figures, in one process", one.get("write_run_s"), 1.0, "s"),
        ("a run folder a Ray worker returns (a sweep's, without figures)", folder.get("bytes_per_run"), 1e-3, "kB"),
        ("the driver writing one such folder", folder.get("driver_write_s"), 1e3, "ms"),
        ("a Ray task's round trip (no-op tasks)", d.get("ray_task_round_trip_s"), 1e3, "ms"),
        ("the driver's planning per run (resolve the scenario, hash the id)", d.get("driver_plan_s_per_run"), 1e3,
         "ms"),
    ]
    rows = [[what, fmt(v * scale), unit] for what, v, scale, unit in costs if v is not None]
    if rows:
        page.add("## What a run costs", "", *table(["cost", "value", "unit"], rows))


def tune(src: Path, d: dict[str, Any], page: Page) -> None:
    """A tuning study (``tune.json``): the budget, the best trial, every trial, the study's figures.

    Read defensively: ``trials`` (each ``number``, ``params``, ``value`` or ``values``, ``state``),
    ``best`` or ``best_trial``, ``budget``, ``provenance``; what is missing is said, not guessed."""
    prov = d.get("provenance")
    _stamp(page, prov)
    what = [f"{k}: `{d[k]}`" for k in ("task", "controller", "engine", "study") if d.get(k) is not None]
    if what:
        page.add("; ".join(what) + ".", "")
    page.add(*provenance_lines(prov))
    budget = d.get("budget")
    if isinstance(budget, dict) and budget:
        page.add("## Budget", "", *table(["key", "value"], [[k, fmt(v)] for k, v in budget.items()]))
    elif budget is not None:
        page.add("## Budget", "", fmt(budget), "")
    else:
        page.add("## Budget", "", "not recorded in tune.json", "")
    trials = [t for t in d.get("trials") or [] if isinstance(t, dict)]
    best = d.get("best") or d.get("best_trial")
    if not isinstance(best, dict):
        done = [t for t in trials if str(t.get("state", "")).upper() == "COMPLETE" and _value(t) is not None]
        best = max(done, key=_value) if done else None
        if best is not None:
            page.add("The file names no best trial: the highest value of the completed trials is shown.", "")
    page.add("## Best trial", "")
    if isinstance(best, dict):
        page.add(f"Trial {best.get('number', '?')}, value {fmt(_value(best))}.", "",
                 *table(["parameter", "value"], [[f"`{k}`", fmt(v, 4)] for k, v in (best.get("params") or {}).items()]))
    else:
        page.add("none (no completed trial)", "")
    keys = sorted({k for t in trials for k in (t.get("params") or {})})
    states: dict[str, int] = {}
    for t in trials:
        states[str(t.get("state", "?"))] = states.get(str(t.get("state", "?")), 0) + 1
    page.add(f"## Trials ({len(trials)}: " + ", ".join(f"{n} {s}" for s, n in sorted(states.items())) + ")", "")
    page.add(*table(["trial", "state", "value", *(f"`{k}`" for k in keys)],
                    [[t.get("number", i), badge(str(t.get("state", "?"))), fmt(_value(t)),
                      *(fmt((t.get("params") or {}).get(k), 4) for k in keys)] for i, t in enumerate(trials)]))
    page.figures(sorted(p for p in src.rglob("*.png")), "figures", "## Figures")


def training(src: Path, d: dict[str, Any], page: Page) -> None:
    """A training (``train.json``): budget and wall time, the learning curve against the book's best
    law on the same evaluation seeds, the final evaluation, the hyperparameters."""
    prov = d.get("provenance")
    _stamp(page, prov)
    b, ref, fin = d.get("budget") or {}, d.get("book_reference") or {}, d.get("final") or {}
    page.add(f"{fmt(d.get('steps'))} environment steps of 10 ms (budget {fmt(b.get('steps'))}, {b.get('n_envs')} "
             f"environments, episodes of {fmt(b.get('episode_s'))} s, learner seed {d.get('seed')}) in "
             f"{fmt(d.get('wall_time_s'))} s of wall time ({fmt(d.get('steps_per_s'))} steps/s, evaluations "
             f"included). Evaluated in the control loop on seeds {b.get('eval_seeds')} every "
             f"{fmt(b.get('eval_every'))} steps, 60 s runs scored by the task's rule.", "")
    page.add(*provenance_lines(prov))
    best = ref.get("best")
    page.add(f"**Final**: mean score {fmt(fin.get('mean_score'))} (success {fin.get('success_rate', 0):.0%}; "
             f"progress {fmt(fin.get('progress_speed_mps'))} m/s, mean ‖τ‖ {fmt(fin.get('mean_torque_norm_nm'))} N m"
             + (f"; why not: {'; '.join(fin['why'])}" if fin.get("why") else "") + f"). The book's best law on the "
             f"same seeds: {best} at {fmt(ref.get('best_score'))}.", "")
    if (src / "learning_curve.png").exists():
        page.add(f"![learning curve]({page.copy(src / 'learning_curve.png')})", "")
    page.add("## The curve", "", *table(["steps", "wall [s]", "mean score", "success", "progress [m/s]",
                                         "mean ‖τ‖ [N m]"],
                                        [[fmt(p.get("steps")), fmt(p.get("wall_s")), fmt(p.get("mean_score")),
                                          f"{p.get('success_rate', 0):.0%}", fmt(p.get("progress_speed_mps")),
                                          fmt(p.get("mean_torque_norm_nm"))] for p in d.get("curve") or []]))
    page.add("## The book's laws on the evaluation seeds", "", *table(
        ["law", "mean score"], [[k, fmt(v)] for k, v in (ref.get("mean_score") or {}).items()]))
    page.add("## Hyperparameters", "", *table(["key", "value"], [[k, fmt(v)] for k, v in
                                                                 (d.get("hyperparameters") or {}).items()]))


def _value(t: dict[str, Any]) -> float | None:
    v = t.get("value")
    if v is None and isinstance(t.get("values"), list) and t["values"]:
        v = t["values"][0]
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


SWEEP_MAX_ROWS = 300
"""Rows of a sweep shown on its page (``sweep.csv`` has them all)."""


def sweep(src: Path, d: dict[str, Any], page: Page) -> None:
    """A sweep (``sweep.json``): what was swept, one row per run, the figures against each key."""
    prov = d.get("provenance")
    _stamp(page, prov)
    page.add(f"Scenario `{d.get('scenario')}`; grid {d.get('grid') or '{}'}; random {d.get('random') or '{}'} × "
             f"{d.get('samples', 1)} sample(s); {d.get('seeds', 1)} seed(s); "
             f"engines {', '.join(d.get('engines', []))}; "
             f"executor {d.get('executor', '?')}; {d.get('ran', '?')} run now, {d.get('skipped', '?')} skipped, "
             f"{d.get('retried', '?')} retried; wall time {fmt(d.get('wall_time_s'))} s.", "")
    page.add(*provenance_lines(prov, note=f"code revision of the runs: `{d.get('revision', 'not recorded')}`"))
    rows = d.get("rows", [])
    pkeys = sorted({k for r in rows for k in r.get("params", {})})
    from snake_mj.experiments.sweep import figure_metrics

    mkeys = list(figure_metrics(rows)) if rows else []
    shown = rows[:SWEEP_MAX_ROWS]
    if len(rows) > len(shown):
        page.add(f"The first {len(shown)} of {len(rows)} runs; `sweep.csv` has every one.", "")
    page.add(
        "## Runs",
        "",
        *table(
            ["run", "engine", *(f"`{k}`" for k in pkeys), "status", *mkeys],
            [
                [
                    f"`{r.get('id', '')[:10]}`",
                    r.get("engine"),
                    *(fmt(r.get("params", {}).get(k), 4) for k in pkeys),
                    _status(r),
                    *(fmt(r.get("metrics", {}).get(k)) for k in mkeys),
                ]
                for r in shown
            ],
        ),
    )
    page.figures(sorted((src / "figures").glob("*.png")), "figures", "## Figures")


__all__ = ["STUDY_COLUMNS", "bench", "crosscheck", "executors", "headline_counts", "leaderboard", "measured_text",
           "study", "sweep", "training", "tune"]
