"""``snake-mj study``: a book chapter's scenarios on one or both engines, the chapter's comparison
figures (controllers overlaid), and each of the chapter's claims decided by its rule.

A study is data (``snake_mj/scenarios/studies/<name>.toml``): a title, the runs (label, scenario,
``--set`` overrides), optionally the engines it is about, and the claims (see
:mod:`snake_mj.experiments.claims`). The study only composes runs: each run is an ordinary run folder under
``OUT/runs/<label>-<engine>/``; ``OUT/<engine>/`` holds the overlaid figures and the compare
table; ``OUT/claims.json`` and ``OUT/claims.md`` the verdicts. A run on an engine that its
scenario does not support is recorded as ``unavailable``; a run that diverges or fails keeps its outputs and
never stops the others.
"""

from __future__ import annotations

import json
import re
import time
import tomllib
import traceback
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.experiments.claims import (
    DIRECTION_MARGIN,
    OUTCOMES,
    SIZE_BAND,
    Claim,
    decide,
    headline,
    metric_value,
    parse_claim,
    rules_lines,
)
from snake_mj.experiments.score import stalled
from snake_mj.parallel.executor import run_all
from snake_mj.parallel.progress import Progress
from snake_mj.scenarios import ENGINES, catalog_dir

TABLE_KEYS = (("final_cm", "final CM [m]"), ("distance_m", "distance [m]"), ("progress_m", "progress [m]"),
              ("mean_vt_mps", "mean v_t [m/s]"), ("mean_vt_over_vref", "v_t / v_ref"),
              ("mean_vt_error_mps", "mean ṽ_t [m/s]"), ("rms_head_angle_error_rad", "RMS θ̃_n [rad]"),
              ("rms_vhc_norm_rad", "RMS ‖h‖ [rad]"), ("min_vhc_norm_rad", "min ‖h‖ [rad]"),
              ("mean_torque_norm_nm", "mean ‖τ‖ [N m]"), ("mean_gait_frequency_radps", "mean λ̇ [rad/s]"),
              ("torque_saturation_fraction", "saturation"))
"""The chapter table's columns for snake runs (settling window t ≥ t_settle, as in metrics.json);
a study of another robot tables its task's ``main_metrics``."""
CLAIMS_FORMAT = 2
"""Version of claims.json (2: each claim's readings, summary and outcome per engine, the headline
counts; 1, unversioned: a verdict per engine only)."""

_STUDY_KEYS = {"title", "book", "engines", "runs", "claims", "base", "set"}
_RUN_KEYS = {"label", "scenario", "set", "keep_plant"}


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: a label (used by the claims), a scenario and its overrides.

    ``keep_plant``: a reference run on a plant of its own (the channel study's flat-ground run), to
    which a variant study does not add its overrides.
    """

    label: str
    scenario: str
    overrides: tuple[str, ...] = ()
    keep_plant: bool = False


@dataclass(frozen=True)
class Study:
    name: str
    title: str
    book: str
    engines: tuple[str, ...]
    runs: tuple[RunSpec, ...]
    claims: tuple[Claim, ...]


def studies_dir() -> Path:
    return catalog_dir() / "studies"


READINGS_FILE = "readings.toml"
"""The figure readings beside the study files (:mod:`snake_mj.experiments.readings`), not a study."""


def study_names() -> list[str]:
    """Names of the shipped studies, sorted."""
    return sorted(p.stem for p in studies_dir().glob("*.toml") if p.name != READINGS_FILE)


def load_study(name_or_path: str) -> Study:
    """A shipped study by name, or a study file by path (strict keys; errors name the key)."""
    path = Path(name_or_path)
    if not path.suffix:
        path = studies_dir() / f"{name_or_path}.toml"
        if not path.exists():
            raise ScenarioError("study", f"{name_or_path!r}: no such study (studies: {study_names()})")
    try:
        d = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(str(path), str(e)) from None
    for k in d:
        if k not in _STUDY_KEYS:
            raise ScenarioError(k, f"unknown study key (keys: {sorted(_STUDY_KEYS)})")
    if "base" in d:
        return _variant(path.stem, d)
    if "set" in d:
        raise ScenarioError("set", "only a variant study (with `base`) takes overrides for all its runs")
    engines = tuple(d.get("engines", ENGINES))
    for e in engines:
        if e not in ENGINES:
            raise ScenarioError("engines", f"{e!r}: must be one of {ENGINES}")
    runs = []
    for i, r in enumerate(d.get("runs", [])):
        for k in r:
            if k not in _RUN_KEYS:
                raise ScenarioError(f"runs[{i}].{k}", f"unknown key (keys: {sorted(_RUN_KEYS)})")
        if not isinstance(r.get("label"), str) or not isinstance(r.get("scenario"), str):
            raise ScenarioError(f"runs[{i}]", "needs a label and a scenario (strings)")
        if not isinstance(r.get("keep_plant", False), bool):
            raise ScenarioError(f"runs[{i}].keep_plant", f"{r['keep_plant']!r}: must be true or false")
        runs.append(RunSpec(r["label"], r["scenario"], tuple(r.get("set", ())), bool(r.get("keep_plant", False))))
    if not runs:
        raise ScenarioError("runs", "a study needs at least one run")
    labels = {r.label for r in runs}
    if len(labels) != len(runs):
        raise ScenarioError("runs", "run labels must be unique")
    claims = tuple(parse_claim(c, f"claims[{i}]", labels) for i, c in enumerate(d.get("claims", [])))
    if len({c.id for c in claims}) != len(claims):
        raise ScenarioError("claims", "claim ids must be unique")
    cited = [(i, c.reading) for i, c in enumerate(claims) if c.reading]
    if cited:
        from snake_mj.experiments.readings import load as load_readings

        known = load_readings()
        for i, r in cited:
            if r not in known:
                raise ScenarioError(f"claims[{i}].reading", f"{r!r}: no such reading (readings.toml: {sorted(known)})")
    return Study(path.stem, d.get("title", path.stem), d.get("book", ""), engines, tuple(runs), claims)


def _variant(name: str, d: dict[str, Any]) -> Study:
    """A study that repeats another one's runs and claims (``base``) with overrides added to every
    run (``set``): the same chapter on a differently configured plant, its rules unchanged."""
    if "runs" in d or "claims" in d:
        raise ScenarioError("base", "a variant study takes its runs and claims from its base study")
    base = load_study(str(d["base"]))
    extra = d.get("set", [])
    if not isinstance(extra, list) or not all(isinstance(x, str) for x in extra):
        raise ScenarioError("set", f"bad value {extra!r}: a list of 'key=value' strings")
    engines = tuple(d.get("engines", base.engines))
    for e in engines:
        if e not in ENGINES:
            raise ScenarioError("engines", f"{e!r}: must be one of {ENGINES}")
    runs = tuple(r if r.keep_plant else replace(r, overrides=r.overrides + tuple(extra)) for r in base.runs)
    return Study(name, d.get("title", base.title), d.get("book", base.book), engines, runs, base.claims)


def slug(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", label.replace("κ", "kappa")).strip("_")


def _one_run(args: tuple[RunSpec, str, tuple[str, ...], str, bool, bool]) -> dict[str, Any]:
    """Run one (spec, engine) into its folder; never raises (a failure is a status). ``resume``:
    a folder that holds this very run (its resolved scenario, metrics written) is read, not rerun."""
    spec, engine, extra, out_dir, rrd, resume = args
    row: dict[str, Any] = {"label": spec.label, "scenario": spec.scenario, "set": list(spec.overrides),
                           "engine": engine, "dir": out_dir, "status": "failed", "reason": "", "metrics": {}}
    try:
        from snake_mj import api
        from snake_mj.scenarios import load

        sc = load(spec.scenario, list(spec.overrides) + list(extra))
        if engine not in sc.engines:
            row.update(status="unavailable", reason=f"scenario {sc.name!r} has no {engine!r} engine")
            return row
        done = Path(out_dir)
        if resume and (done / "metrics.json").is_file() and (done / "scenario.toml").is_file() \
                and (done / "scenario.toml").read_text() == sc.to_toml():
            m = json.loads((done / "metrics.json").read_text())
            row.update(status=m["status"], reason=m.get("reason") or "", metrics=m, stalled=stalled(m), resumed=True)
            return row
        res = api.simulate(sc, engine)
        out = api.write_run(res, Path(out_dir), rrd=rrd)
        row.update(status=res.status, reason=res.reason or "", metrics=out.metrics, stalled=stalled(out.metrics))
    except Exception as e:  # a failing run never loses the others
        row.update(status="failed", reason=f"{type(e).__name__}: {e}", traceback=traceback.format_exc())
    return row


def run_study(study: Study, engines: tuple[str, ...] | None = None, duration_s: float | None = None,
              out: Path | None = None, jobs: int = 1, rrd: bool = True, quiet: bool = False,
              resume: bool = False) -> dict[str, Any]:
    """Run every (run, engine) of ``study``, draw the overlays, decide the claims.

    Args:
        study: the study (``load_study``: ``ch2`` ... ``ch6``, ``kappa`` or a study file).
        engines: the engines (default: the study's).
        duration_s: simulated seconds per run (default: each scenario's, 300 s).
        out: output folder (default ``runs/study-<name>-<UTC stamp>``).
        jobs: runs in parallel processes.
        rrd: write each run's ``run.rrd``.
        quiet: no progress bar (shown on a terminal only: :mod:`snake_mj.parallel.progress`).
        resume: reuse the run folders of ``out`` that hold the same run (the same resolved scenario,
            metrics written): the claims are decided again without rerunning them.

    Returns:
        The dict written as ``claims.json``, with the runs and their metrics, each claim with its
            measured values and verdict per engine, the rules and the provenance.
    """
    engines = tuple(e for e in (engines or study.engines) if e in study.engines) or study.engines
    out = Path(out) if out else Path("runs") / f"study-{study.name}-{time.strftime('%Y%m%dT%H%M%S', time.gmtime())}"
    out.mkdir(parents=True, exist_ok=True)
    extra = (f"duration_s={duration_s!r}",) if duration_s is not None else ()
    tasks = [(r, e, extra, str(out / "runs" / f"{slug(r.label)}-{e}"), rrd, resume)
             for e in engines for r in study.runs]
    t0 = time.perf_counter()
    with Progress(len(tasks), f"study {study.name}", quiet) as tick:
        rows = run_all(_one_run, tasks, jobs, on_result=tick)
    wall = time.perf_counter() - t0
    for e in engines:
        done = [r for r in rows if r["engine"] == e and Path(r["dir"], "metrics.json").exists()]
        if done:
            from snake_mj.experiments.compare import compare

            compare([Path(r["dir"]) for r in done], out / e, labels=[r["label"] for r in done])
    result = _claims_json(study, engines, rows, duration_s, wall) | {"out": str(out)}
    (out / "claims.json").write_text(json.dumps(result, indent=2, ensure_ascii=False))
    (out / "claims.md").write_text(claims_markdown(result))
    return result


def table_keys(rows: list[dict[str, Any]]) -> list[tuple[str, str]]:
    """The chapter table's (metric, header) columns: :data:`TABLE_KEYS` when a run is a snake's (its
    scene drawn in the snake's style, or no run says), then the ``main_metrics`` of the other
    robots' runs (their cost left out)."""
    ms = [r["metrics"] for r in rows if r.get("metrics")]

    def is_snake(m: dict[str, Any]) -> bool:
        return (m.get("scene") or {}).get("style", "snake") == "snake"

    cols = list(TABLE_KEYS) if not ms or any(is_snake(m) for m in ms) else []
    for m in ms:
        if is_snake(m):
            continue
        for k in m.get("main_metrics") or ():
            if k != "real_time_factor" and all(k != c for c, _ in cols):
                cols.append((k, k))
    return cols


def _claims_json(study: Study, engines: tuple[str, ...], rows: list[dict[str, Any]], duration_s: float | None,
                 wall: float) -> dict[str, Any]:
    by_engine = {e: {r["label"]: r for r in rows if r["engine"] == e} for e in engines}
    claims = []
    for c in study.claims:
        item: dict[str, Any] = {"id": c.id, "text": c.text, "book": c.book, "origin": c.origin, "reading": c.reading,
                                "rule": c.rule_dict(),
                                "rule_text": c.rule_text(), "measured": {}, "verdict": {}, "reason": {},
                                "readings": [{"name": r.name, "note": r.note, "rule": r.claim.rule_dict(),
                                              "rule_text": r.claim.rule_text(), "measured": {}, "verdict": {},
                                              "reason": {}} for r in c.readings],
                                "summary": {}, "flipped_by": {}, "outcome": {}}
        for e in engines:
            d = decide(c, by_engine[e], e)
            item["measured"][e], item["verdict"][e] = d["measured"], d["verdict"]
            if d["reason"]:
                item["reason"][e] = d["reason"]
            for r in item["readings"]:
                got = d["readings"][r["name"]]
                r["measured"][e], r["verdict"][e] = got["measured"], got["verdict"]
                if got["reason"]:
                    r["reason"][e] = got["reason"]
            item["summary"][e], item["flipped_by"][e], item["outcome"][e] = d["summary"], d["flipped_by"], d["outcome"]
        claims.append(item)
    cols = table_keys(rows)
    named = {m.partition(".")[0] for c in study.claims for x in (c, *(r.claim for r in c.readings))
             for m in (x.metric, x.b_metric) if m}
    runs = [{k: r[k] for k in ("label", "scenario", "set", "engine", "dir", "status", "reason")}
            | {"stalled": r.get("stalled", "")}
            | {"metrics": {k: r["metrics"].get(k) for k, _ in cols} | _extra_metrics(r["metrics"])
               | {k: r["metrics"].get(k) for k in sorted(named)}}
            for r in rows]
    from snake_mj.outputs.provenance import record

    out = {"format": CLAIMS_FORMAT, "chapter": study.name, "title": study.title, "book": study.book,
           "engines": list(engines), "duration_s": duration_s, "wall_time_s": wall, "provenance": record(),
           "rules": {"direction_margin": DIRECTION_MARGIN, "size_band": list(SIZE_BAND)},
           "headline": {e: headline([c["outcome"][e] for c in claims if c["origin"] == "book"]) for e in engines},
           "table": [list(c) for c in cols], "runs": runs, "claims": claims}
    if any(c["origin"] == "project" for c in claims):
        out["headline_project"] = {e: headline([c["outcome"][e] for c in claims if c["origin"] == "project"])
                                   for e in engines}
    return out


def _extra_metrics(m: dict[str, Any]) -> dict[str, Any]:
    """Controller-specific summaries (gains, TDE margins, TDE errors) and the run's cost."""
    keep = ("final_", "max_eta", "min_tde", "rms_xi", "rms_eps", "duration_s", "wall_time_s", "real_time_factor",
            "rms_vt_error_mps", "mean_vt_mps", "cm_cross_amplitude_m", "rms_centre_offset_m", "max_wall_penetration_m",
            "all_links_inside", "mujoco_warnings", "seed", "kappa", "progress_m", "min_vhc_norm_rad",
            "vt_error_at_equilibrium_mps", "mean_vt_over_vref", "control_energy_nm2s", "path_length_m")
    return {k: v for k, v in m.items() if k.startswith(keep) and k not in ("final_cm",)}


def _fmt(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, list):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |"


def _measured(m: dict[str, Any], reason: str) -> str:
    return ", ".join(f"{k} {_fmt(v)}" for k, v in m.items()) or reason




def headline_lines(result: dict[str, Any]) -> list[str]:
    """The headline table (claims per outcome, per engine) of a claims.json, as Markdown lines."""
    lines = ["| engine | " + " | ".join(OUTCOMES) + " |", "|---|" + "---|" * len(OUTCOMES)]
    for e in result["engines"]:
        counts = result["headline"][e]
        lines.append(_row([e, *(str(counts.get(o, 0)) for o in OUTCOMES)]))
    for e, counts in (result.get("headline_project") or {}).items():
        lines.append(_row([f"{e}, the project's own questions", *(str(counts.get(o, 0)) for o in OUTCOMES)]))
    return lines


def claims_markdown(result: dict[str, Any]) -> str:
    """claims.md: the headline counts, the chapter table per engine, then each claim with its rule,
    verdicts and summaries, and each reading with its verdicts."""
    eng = result["engines"]
    dur = result["duration_s"]
    cols = [tuple(c) for c in result.get("table") or TABLE_KEYS]
    lines = [f"# {result['title']}", "", f"Book: {result['book']}. Engines: {', '.join(eng)}. "
             f"Duration: {'each scenario’s own' if dur is None else f'{dur:g} s'}. "
             f"Wall time: {result['wall_time_s']:.0f} s.", ""]
    if result["claims"]:
        lines += ["## Headline", "", "The book's claims by outcome (a claim that a reading flips counts as "
                  "`depends on reading`, whatever its own verdict):", "", *headline_lines(result), ""]
    for e in eng:
        lines += [f"## Runs on {e}", "", _row(["run", "status", *(h for _, h in cols)]),
                  "|---|---|" + "---|" * len(cols)]
        for r in result["runs"]:
            if r["engine"] != e:
                continue
            status = f"{r['status']}: {r['reason']}" if r["status"] != "completed" else r.get("stalled") or "completed"
            lines.append(_row([r["label"], status, *(_fmt(r["metrics"].get(k)) for k, _ in cols)]))
        lines.append("")
    if result["claims"]:
        lines += ["## Claims", "", *rules_lines(DIRECTION_MARGIN, SIZE_BAND),
                  _row(["claim", "rule", *(f"{e}: {x}" for e in eng for x in ("measured", "verdict", "summary"))]),
                  "|---|---|" + "---|---|---|" * len(eng)]
        for c in result["claims"]:
            cells = []
            for e in eng:
                cells += [_measured(c["measured"][e], c["reason"].get(e, "")), f"**{c['verdict'][e]}**",
                          c["summary"][e]]
            own = " (the project's question, not the book's)" if c["origin"] == "project" else ""
            lines.append(_row([f"`{c['id']}`: {c['text']}{own}", c["rule_text"], *cells]))
        lines += [
            "",
            "### Readings",
            "",
            _row(["claim", "reading", "rule", *(f"{e}: verdict (measured)" for e in eng)]),
            "|---|---|---|" + "---|" * len(eng),
        ]
        for c in result["claims"]:
            for r in c["readings"]:
                name = f"{r['name']}: {r['note']}" if r["note"] else r["name"]
                lines.append(_row([f"`{c['id']}`", name, r["rule_text"],
                                   *(f"**{r['verdict'][e]}** ({_measured(r['measured'][e], r['reason'].get(e, ''))})"
                                     for e in eng)]))
        lines += ["", "### What the book says", ""]
        lines += [f"- `{c['id']}`: {c['book']}" for c in result["claims"]]
    return "\n".join(lines) + "\n"


__all__ = ["CLAIMS_FORMAT", "RunSpec", "Study", "claims_markdown", "headline_lines", "load_study", "metric_value",
           "run_study", "study_names", "table_keys"]
