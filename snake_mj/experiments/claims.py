"""The book's claims as data, the fixed rules that decide them from measured metrics, and the
alternative readings each claim is decided under as well.

A claim (one ``[[claims]]`` table of a study file, ``snake_mj/scenarios/studies/*.toml``) names a
metric of ``metrics.json`` (``final_cm.0`` indexes a list), the run(s) it is measured on (by run
label) and a rule. The rules are stated on every study page (the history of when each was fixed:
the ch2 verdicts were first published before the rule files, and the readings came later, so a
reader should take the rules as the ones now applied to every claim, not as fixed before any run):

- ``direction`` (``direction = "lower" | "higher"``): r = (b − a)/|b| (lower) or (a − b)/|b|
  (higher), the relative difference in the claimed direction (+: the way the claim says).
  r > 5 % → ``confirmed``; r < −5 % → ``refuted``; in between, or |a − b| within the metric's
  resolution (:data:`RESOLUTION`), → ``no measurable difference``.
- ``size`` (a stated relative change, "about 33 % lower"): the same r lies within half to one
  and a half times the stated size; |a − b| within the resolution is ``no measurable difference``.
- ``about`` (a stated value, "about 13 mm"): a / stated lies within [0.5, 1.5].
- ``ratio`` (a stated ratio, "comparable", "identical range" = 1): a / b lies within half to one
  and a half times the stated ratio.
- ``range`` (a stated interval read off a figure, "x ≈ 3-3.5 m"): lo ≤ a ≤ hi.

``abs = true`` compares magnitudes (|mean ṽ_t| for "better velocity tracking"). ``b_metric``
reads another metric on b (a run against itself: "the settled peak below the whole run's").
A claim is ``not applicable`` on an engine when a run it needs did not complete (not
implemented, diverged, failed), **stalled** (it completed but did not make the task's progress or
never formed its gait: :func:`snake_mj.experiments.score.stalled`, the board's rule and wording),
or its metric is null; the reason is recorded with the verdict.
``origin = "project"`` marks a question the project asks that the book does not state.

**Readings.** A sentence of the book can often be parameterized in more than one equally fair
way: the settling window or the whole run, the 5 % margin or a plain comparison, "similar" as a
ratio within ½-1½ or as the same order of magnitude, a mean or an RMS, displacement or path
length, or another run (ASMC's η(0)). Each claim lists its alternative readings
(``[[claims.readings]]``: a ``name`` and the keys it changes, :data:`READING_KEYS`), written with
the claim before any run. Each reading is decided by the same rules; ``margin`` (direction) and
``band`` (size, about, ratio) exist for readings only, so a claim's own rule stays the fixed one.
The summary (:func:`summarize`) is ``robust`` when no reading that could be decided contradicts
the claim's verdict (a reading with no measurable difference contradicts nothing), else
``depends on reading (<the readings that flip it>)``. A claim whose own comparison shows no
measurable difference is ``no measurable difference``, whatever its readings say: the plain
comparison keeps the resolution, so noise is never a reading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from snake_mj.errors import ScenarioError

RULES = ("direction", "size", "about", "ratio", "range")
DIRECTION_MARGIN = 0.05
"""A direction holds when it holds by more than 5 % (issue 11)."""
SIZE_BAND = (0.5, 1.5)
"""A stated size holds when the measured one lies within half to one and a half times it."""
NMD = "no measurable difference"
VERDICTS = ("confirmed", "refuted", NMD, "not applicable")
OUTCOMES = ("confirmed", "refuted", NMD, "depends on reading", "not applicable")
"""A claim's headline category on one engine: its verdict when no decided reading contradicts
it, ``depends on reading`` when one does."""

RESOLUTION: dict[str, tuple[float, str]] = {
    "m": (1e-3, "1 mm: the thinnest dimension of the book's robots, the wall's rubber layer r_rub (Table 6.1)"),
    "m/s": (1e-4, "0.1 mm/s: 3 cm over a 300 s run, 1 mm over the 10 s a figure's line is drawn over"),
    "rad": (1e-4, "1e-4 rad (0.006°): below a 14-bit joint encoder's step (2π/2¹⁴ = 3.8e-4 rad)"),
    "rad/s": (1e-3, "1e-3 rad/s: a thousandth of the gait's 1 rad/s, 0.3 rad of gait phase over 300 s"),
    "N m": (1e-3, "1 mN m: 0.014 % of the 7 N m actuator limit (§2.5.4)"),
    "s": (1e-2, "10 ms: the logging period a time is read from (log_dt_s)"),
    "J": (1e-3, "1 mJ: the work of 1 mN m over 1 rad of joint travel"),
    "N² m² s": (1e-3, "(1 mN m)² over 300 s is 3e-4 N² m² s: below it, no torque difference at the 1 mN m resolution"),
    "1/s²": (1e-3, "a gain's thousandth of its unit: the switching gains are 0.1-20 (Tables 2.3-4.2)"),
    "1/s": (1e-3, "a rate's thousandth of its unit"),
    "rad/s²": (1e-3, "an acceleration error's thousandth of its unit"),
    "-": (1e-3, "a dimensionless ratio or fraction: one part in a thousand (one control step in 1000)"),
}
"""The resolution of each unit: an absolute floor below which two measured values of a metric in that
unit are not told apart (a direction or size claim whose |a − b| is within it shows no measurable
difference). The reasons are physical or of the measurement; far above float noise."""

_SUFFIX_UNITS = (("_nm2s", "N² m² s"), ("_radps", "rad/s"), ("_mps", "m/s"), ("_rad", "rad"), ("_nm", "N m"),
                 ("_m", "m"), ("_s", "s"), ("_j", "J"), ("_fraction", "-"), ("_growth", "-"), ("_per_pass", "-"))
_QUALIFIERS = ("_all", "_settled", "_initial", "_last_third", "_after_settle", "_joints")
ORIGINS = ("book", "project")

_KEYS = {"id", "text", "book", "rule", "metric", "a", "b", "b_metric", "direction", "stated", "range", "abs",
         "engines", "origin", "readings", "reading"}
READING_KEYS = ("name", "note", "rule", "metric", "b_metric", "a", "b", "direction", "margin", "band", "stated",
                "range", "abs")
"""The keys a reading may set (``name`` and ``note`` describe it, the others replace the claim's; a
reading with another ``rule`` drops the claim's keys that rule does not use)."""
_NEEDS = {"direction": ("b", "direction"), "size": ("b", "direction", "stated"), "about": ("stated",),
          "ratio": ("b", "stated"), "range": ("range",)}


@dataclass(frozen=True)
class Claim:
    """One claim of a chapter, or one reading of it (see the module docstring for the fields)."""

    id: str
    text: str
    book: str
    rule: str
    metric: str
    a: str
    b: str | None = None
    direction: str | None = None
    stated: float | None = None
    range: tuple[float, float] | None = None
    abs: bool = False
    engines: tuple[str, ...] | None = None
    b_metric: str | None = None
    origin: str = "book"
    reading: str | None = None
    """The figure reading the claim tests (``readings.toml``'s id; the site's readings page)."""
    margin: float = DIRECTION_MARGIN
    band: tuple[float, float] = SIZE_BAND
    readings: tuple[Reading, ...] = ()

    def rule_dict(self) -> dict[str, Any]:
        d = {"rule": self.rule, "metric": self.metric, "a": self.a}
        for k in ("b", "b_metric", "direction", "stated", "range"):
            v = getattr(self, k)
            if v is not None:
                d[k] = list(v) if isinstance(v, tuple) else v
        if self.abs:
            d["abs"] = True
        if self.rule == "direction" and self.margin != DIRECTION_MARGIN:
            d["margin"] = self.margin
        if self.rule in ("size", "about", "ratio") and self.band != SIZE_BAND:
            d["band"] = list(self.band)
        return d

    def rule_text(self) -> str:
        m = f"|{self.metric}|" if self.abs else self.metric
        lo, hi = self.band
        if self.b_metric:
            mb = f"|{self.b_metric}|" if self.abs else self.b_metric
            other = f"{mb} of {self.b}"
            m_a = f"{m} of {self.a}"
        else:
            other, m_a = str(self.b), f"{m}: {self.a}"
        if self.rule == "direction":
            by = f"by > {self.margin:.0%}" if self.margin > 0 else "(plain comparison)"
            return f"{m_a} {self.direction} than {other} {by}"
        if self.rule == "size":
            return f"{m_a} {self.direction} than {other} by {lo:g}-{hi:g} × {self.stated:.0%}"
        if self.rule == "about":
            return f"{m} of {self.a} within {lo:g}-{hi:g} × {self.stated:g}"
        if self.rule == "ratio":
            return f"{m_a} / {other} within {lo:g}-{hi:g} × {self.stated:g}"
        return f"{m} of {self.a} in [{self.range[0]:g}, {self.range[1]:g}]"  # type: ignore[index]


@dataclass(frozen=True)
class Reading:
    """An alternative reading of a claim: its name, why it is fair, and the claim as it reads it."""

    name: str
    note: str
    claim: Claim


def _number(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def _pair(v: Any, where: str, what: str) -> tuple[float, float]:
    if not (isinstance(v, list) and len(v) == 2 and all(_number(x) for x in v) and v[0] <= v[1]):
        raise ScenarioError(where, f"{v!r}: must be {what}")
    return float(v[0]), float(v[1])


def _fields(d: dict[str, Any], where: str, labels: set[str]) -> dict[str, Any]:
    """The rule fields of a claim's (or a reading's merged) table, validated; errors name ``where.key``."""
    for k in ("id", "text", "book", "rule", "metric", "a"):
        if not isinstance(d.get(k), str) or not d[k]:
            raise ScenarioError(f"{where}.{k}", "required, a non-empty string")
    rule = d["rule"]
    if rule not in RULES:
        raise ScenarioError(f"{where}.rule", f"{rule!r}: must be one of {RULES}")
    for k in _NEEDS[rule]:
        if k not in d:
            raise ScenarioError(f"{where}.{k}", f"required by rule {rule!r}")
    for k in ("a", "b"):
        if k in d and d[k] not in labels:
            raise ScenarioError(f"{where}.{k}", f"{d[k]!r} is not a run label of this study ({sorted(labels)})")
    if "b_metric" in d and ("b" not in d or not isinstance(d["b_metric"], str) or not d["b_metric"]):
        raise ScenarioError(f"{where}.b_metric", "a non-empty string, with a run b to read it on")
    if "direction" in d and d["direction"] not in ("lower", "higher"):
        raise ScenarioError(f"{where}.direction", f"{d['direction']!r}: must be 'lower' or 'higher'")
    stated = d.get("stated")
    if stated is not None and (not _number(stated) or stated == 0):
        raise ScenarioError(f"{where}.stated", f"{stated!r}: must be a finite non-zero number")
    rng = d.get("range")
    if rng is not None:
        rng = _pair(rng, f"{where}.range", "[lo, hi] with lo <= hi")
    out = dict(rule=rule, metric=d["metric"], a=d["a"], b=d.get("b"), b_metric=d.get("b_metric"),
               direction=d.get("direction"), stated=None if stated is None else float(stated), range=rng,
               abs=bool(d.get("abs", False)))
    if "margin" in d:
        if rule != "direction" or not _number(d["margin"]) or not 0 <= d["margin"] < 1:
            raise ScenarioError(f"{where}.margin", f"{d['margin']!r}: a number in [0, 1), for a direction rule")
        out["margin"] = float(d["margin"])
    if "band" in d:
        if rule not in ("size", "about", "ratio"):
            raise ScenarioError(f"{where}.band", f"only a size, about or ratio rule has a band (rule {rule!r})")
        out["band"] = _pair(d["band"], f"{where}.band", "[lo, hi] with lo <= hi")
    return out


def parse_claim(d: dict[str, Any], where: str, labels: set[str]) -> Claim:
    """A :class:`Claim` with its readings from its TOML table; errors name ``where.key``."""
    for k in d:
        if k in ("margin", "band"):  # the claim's own rule is the fixed one
            raise ScenarioError(f"{where}.{k}", "only a reading may change the fixed margin or band")
        if k not in _KEYS:
            raise ScenarioError(f"{where}.{k}", f"unknown key (keys: {sorted(_KEYS)})")
    origin = d.get("origin", "book")
    if origin not in ORIGINS:
        raise ScenarioError(f"{where}.origin", f"{origin!r}: must be one of {ORIGINS}")
    engines = d.get("engines")
    reading = d.get("reading")
    if reading is not None and (not isinstance(reading, str) or not reading):
        raise ScenarioError(f"{where}.reading", f"{reading!r}: a reading's id (readings.toml)")
    claim = Claim(id=d.get("id", ""), text=d.get("text", ""), book=d.get("book", ""), **_fields(d, where, labels),
                  engines=None if engines is None else tuple(engines), origin=origin, reading=reading)
    raw = d.get("readings", [])
    if not isinstance(raw, list) or not all(isinstance(r, dict) for r in raw):
        raise ScenarioError(f"{where}.readings", "a list of tables ([[claims.readings]])")
    readings: list[Reading] = []
    for j, r in enumerate(raw):
        at = f"{where}.readings[{j}]"
        for k in r:
            if k not in READING_KEYS:
                raise ScenarioError(f"{at}.{k}", f"unknown reading key (keys: {list(READING_KEYS)})")
        name = r.get("name")
        if not isinstance(name, str) or not name:
            raise ScenarioError(f"{at}.name", "required, a non-empty string")
        if name in (x.name for x in readings):
            raise ScenarioError(f"{at}.name", f"{name!r}: reading names must be unique within a claim")
        changes = {k: v for k, v in r.items() if k not in ("name", "note")}
        if not changes:
            raise ScenarioError(at, f"reading {name!r} changes nothing (set one of {list(READING_KEYS[2:])})")
        base = {k: v for k, v in d.items() if k not in ("readings", "engines", "origin", "reading")}
        if "rule" in changes:
            used = {
                "direction": {"b", "b_metric", "direction"},
                "size": {"b", "b_metric", "direction", "stated"},
                "about": {"stated"},
                "ratio": {"b", "b_metric", "stated"},
                "range": {"range"},
            }.get(changes["rule"], set())
            rule_keys = ("b", "b_metric", "direction", "stated", "range")
            base = {k: v for k, v in base.items() if k not in rule_keys or k in used}
        fields = _fields(base | changes, at, labels)
        readings.append(Reading(name, str(r.get("note", "")), replace(claim, **fields)))
    return replace(claim, readings=tuple(readings))


def metric_unit(path: str, metrics: dict[str, Any] | None = None) -> str | None:
    """The unit of a metric: by its name's unit suffix (``distance_m`` → m, ``mean_vt_mps_all`` →
    m/s, ``final_cm.0`` → m), else by the declared unit of the signal it summarizes
    (``mean_eta_settled`` → η's 1/s²; ``metrics["signals"]``); None when neither says."""
    name = path.partition(".")[0]
    if name == "final_cm":
        return "m"
    base = name
    for q in _QUALIFIERS:
        base = base.removesuffix(q)
    for suffix, unit in _SUFFIX_UNITS:
        if base.endswith(suffix):
            return unit
    signals = (metrics or {}).get("signals") or {}
    for kind in ("final_", "max_", "min_abs_", "min_", "rms_", "first_", "mean_", "growth_"):
        if base.startswith(kind) and base[len(kind):] in signals:
            return "-" if kind == "growth_" else signals[base[len(kind):]].get("unit")
    return None


def resolution(path: str, metrics: dict[str, Any] | None = None) -> float:
    """The absolute resolution of a metric (:data:`RESOLUTION` of its unit; 0 for an unknown unit)."""
    unit = metric_unit(path, metrics)
    return RESOLUTION[unit][0] if unit in RESOLUTION else 0.0


def metric_value(metrics: dict[str, Any], path: str) -> float | None:
    """``metrics[path]``, ``final_cm.0`` indexing a list; None when absent, null or non-finite."""
    name, _, idx = path.partition(".")
    v = metrics.get(name)
    if idx and isinstance(v, list):
        i = int(idx)
        v = v[i] if i < len(v) else None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return float(v)


def evaluate(claim: Claim, runs: dict[str, dict[str, Any]], engine: str) -> tuple[str, dict[str, Any], str]:
    """(verdict, measured figures, reason) of one claim (or reading) on one engine.

    ``runs`` maps a run label to ``{"status": ..., "reason": ..., "metrics": {...}}``.
    """
    if claim.engines is not None and engine not in claim.engines:
        return "not applicable", {}, f"the claim is about {list(claim.engines)} only"
    values: dict[str, float] = {}
    keys: dict[str, str] = {}
    for role in ("a", "b"):
        label = getattr(claim, role)
        if label is None:
            continue
        metric = claim.b_metric if role == "b" and claim.b_metric else claim.metric
        run = runs.get(label)
        if run is None or run.get("status") != "completed":
            why = "not run" if run is None else f"{run.get('status')}: {run.get('reason') or ''}".rstrip(": ")
            return "not applicable", {}, f"run {label!r} {why}"
        if run.get("stalled"):
            return "not applicable", {}, f"run {label!r}: {run['stalled']}"
        v = metric_value(run["metrics"], metric)
        if v is None:
            return "not applicable", {}, f"{metric} of {label!r} is null"
        values[role] = abs(v) if claim.abs else v
        keys[role] = label if claim.b != claim.a or not claim.b_metric else f"{label}: {metric}"
    a, b = values["a"], values.get("b")
    measured: dict[str, Any] = {keys["a"]: a}
    if b is not None:
        measured[keys["b"]] = b
    lo, hi = claim.band
    if claim.rule in ("direction", "size"):
        floor = resolution(claim.metric, runs[claim.a]["metrics"])
        if abs(a - b) <= floor:  # type: ignore[operator]
            return NMD, measured, f"|a − b| = {abs(a - b):.3g} within the resolution {floor:g} of its unit"  # type: ignore[operator]
        if b == 0:
            why = f"{claim.b_metric or claim.metric} of {claim.b!r} is 0: no relative change"
            return "not applicable", measured, why
        r = (b - a) / abs(b) if claim.direction == "lower" else (a - b) / abs(b)  # type: ignore[operator]
        measured["relative"] = r
        if claim.rule == "direction":
            if abs(r) <= claim.margin:
                return NMD, measured, f"|r| = {abs(r):.1%} within the {claim.margin:.0%} margin"
            ok = r > claim.margin
        else:
            ok = lo * claim.stated <= r <= hi * claim.stated  # type: ignore[operator]
    elif claim.rule == "about":
        q = a / claim.stated  # type: ignore[operator]
        measured["ratio_to_stated"] = q
        ok = lo <= q <= hi
    elif claim.rule == "ratio":
        if b == 0:
            return "not applicable", measured, f"{claim.b_metric or claim.metric} of {claim.b!r} is 0: no ratio"
        q = a / b  # type: ignore[operator]
        measured["ratio"] = q
        ok = lo * claim.stated <= q <= hi * claim.stated  # type: ignore[operator]
    else:
        ok = claim.range[0] <= a <= claim.range[1]  # type: ignore[index]
    return ("confirmed" if ok else "refuted"), measured, ""


def summarize(verdict: str, readings: dict[str, str]) -> dict[str, Any]:
    """The summary of a claim's verdict and its readings' verdicts (name → verdict) on one engine.

    Returns:
        ``summary`` (``robust``; ``depends on reading (<names>)``; ``no other reading`` for a claim
        without readings; ``other readings not applicable``; ``not applicable`` when the claim's own
        rule could not be decided; ``no measurable difference`` when its own comparison shows none),
        ``flipped_by`` (the readings whose decided verdict is the opposite one) and ``outcome``
        (:data:`OUTCOMES`: the verdict, or ``depends on reading``).
    """
    if verdict in ("not applicable", NMD):
        return {"summary": verdict, "flipped_by": [], "outcome": verdict}
    decided = {n: v for n, v in readings.items() if v != "not applicable"}
    flips = [n for n, v in decided.items() if v in ("confirmed", "refuted") and v != verdict]
    if flips:
        return {"summary": f"depends on reading ({', '.join(flips)})", "flipped_by": flips,
                "outcome": "depends on reading"}
    summary = "robust" if decided else ("no other reading" if not readings else "other readings not applicable")
    return {"summary": summary, "flipped_by": [], "outcome": verdict}


def decide(claim: Claim, runs: dict[str, dict[str, Any]], engine: str) -> dict[str, Any]:
    """A claim on one engine under its own rule and under each of its readings, and the summary.

    Returns:
        ``verdict``, ``measured``, ``reason`` (the claim's own rule), ``readings`` (name →
            ``{"verdict", "measured", "reason"}``) and the keys of :func:`summarize`.
    """
    v, measured, why = evaluate(claim, runs, engine)
    out: dict[str, Any] = {"verdict": v, "measured": measured, "reason": why, "readings": {}}
    for r in claim.readings:
        rv, rm, rwhy = evaluate(r.claim, runs, engine)
        out["readings"][r.name] = {"verdict": rv, "measured": rm, "reason": rwhy}
    return out | summarize(v, {n: x["verdict"] for n, x in out["readings"].items()})


def rules_lines(margin: float = DIRECTION_MARGIN, band: tuple[float, float] = SIZE_BAND) -> list[str]:
    """The rules as a study page states them: the outcomes, the sign convention of the percentages,
    the units' resolutions (:data:`RESOLUTION`) and what the history of the rules supports."""
    lo, hi = band
    lines = [
        "Rules (`snake_mj/experiments/claims.py`). A claim is decided on each engine as one of five outcomes:",
        "",
        f"- **confirmed** / **refuted**: a direction holds by more than {margin:.0%} of the reference run's value "
        f"(refuted: the other way by more than {margin:.0%}); a stated size, value or ratio lies within "
        f"{lo:g}-{hi:g} times it (refuted: outside); a range holds the value (refuted: it does not);",
        f"- **no measurable difference**: a direction or size whose two values differ by less than the "
        f"resolution of their unit (table below) or, for a direction, by no more than {margin:.0%}; never "
        "*depends on reading* (the plain-comparison reading keeps the resolution, so noise is not a reading);",
        "- **depends on reading**: a decided reading of the claim (its alternatives, written with it in the "
        "study file) gives the opposite verdict; a reading with no measurable difference contradicts nothing;",
        "- **not applicable**: a run it reads did not complete, or **stalled** (it completed but made less "
        "progress along its reference than the board's 0.1 m per 60 s, or its gait never formed: ‖h‖ never "
        "below 0.25 rad; `snake_mj/experiments/score.py`), or its metric is undefined.",
        "",
        "The percentage shown with a direction or size verdict is the relative difference in the direction the "
        "claim states: **+** the way the claim says (for *lower*, (b − a)/|b|), **−** the other way.",
        "",
        "These are the rules every claim is decided by now. The history does not support calling them fixed "
        "before any run: chapter 2's verdicts were first published in the README before the rule files "
        "existed, the alternative readings were added five days later, and the resolutions and the stall "
        "rule came after every study had been run (issue 32).",
        "",
        "| unit | resolution | why |",
        "|---|---|---|",
    ]
    lines += [f"| {unit} | {res:g} | {why} |" for unit, (res, why) in RESOLUTION.items()]
    return lines + [""]


def headline(outcomes: list[str]) -> dict[str, int]:
    """How many claims fall in each of :data:`OUTCOMES` (the count at the top of a chapter's results)."""
    return {o: sum(1 for x in outcomes if x == o) for o in OUTCOMES}


__all__ = ["Claim", "DIRECTION_MARGIN", "NMD", "ORIGINS", "OUTCOMES", "READING_KEYS", "RESOLUTION", "RULES", "Reading",
           "SIZE_BAND", "VERDICTS", "decide", "evaluate", "headline", "metric_unit", "metric_value", "parse_claim",
           "resolution", "rules_lines", "summarize"]
