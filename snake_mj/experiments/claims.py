"""The book's claims as data, the fixed rules that decide them from measured metrics, and the
alternative readings each claim is decided under as well.

A claim (one ``[[claims]]`` table of a study file, ``snake_mj/scenarios/studies/*.toml``) names a
metric of ``metrics.json`` (``final_cm.0`` indexes a list), the run(s) it is measured on (by run
label) and a rule. The rules are fixed before any run and stated in the README:

- ``direction`` (``direction = "lower" | "higher"``): a is lower (higher) than b by more than
  5 % of |b|: r = (b − a)/|b| (lower) or (a − b)/|b| (higher) > 0.05 → ``confirmed``, else
  ``refuted``.
- ``size`` (a stated relative change, "about 33 % lower"): the same r lies within half to one
  and a half times the stated size.
- ``about`` (a stated value, "about 13 mm"): a / stated lies within [0.5, 1.5].
- ``ratio`` (a stated ratio, "comparable", "identical range" = 1): a / b lies within half to one
  and a half times the stated ratio.
- ``range`` (a stated interval read off a figure, "x ≈ 3-3.5 m"): lo ≤ a ≤ hi.

``abs = true`` compares magnitudes (|mean ṽ_t| for "better velocity tracking"). ``b_metric``
reads another metric on b (a run against itself: "the settled peak below the whole run's").
A claim is ``not applicable`` on an engine when a run it needs did not complete (not
implemented, diverged, failed) or its metric is null; the reason is recorded with the verdict.
``origin = "project"`` marks a question the project asks that the book does not state.

**Readings.** A sentence of the book can often be parameterized in more than one equally fair
way: the settling window or the whole run, the 5 % margin or a plain comparison, "similar" as a
ratio within ½-1½ or as the same order of magnitude, a mean or an RMS, displacement or path
length, or another run (ASMC's η(0)). Each claim lists its alternative readings
(``[[claims.readings]]``: a ``name`` and the keys it changes, :data:`READING_KEYS`), written with
the claim before any run. Each reading is decided by the same rules; ``margin`` (direction) and
``band`` (size, about, ratio) exist for readings only, so a claim's own rule stays the fixed one.
The summary (:func:`summarize`) is ``robust`` when every reading that could be decided gives the
claim's verdict, else ``depends on reading (<the readings that flip it>)``.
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
VERDICTS = ("confirmed", "refuted", "not applicable")
OUTCOMES = ("confirmed", "refuted", "depends on reading", "not applicable")
"""A claim's headline category on one engine: its verdict when every reading agrees with it,
``depends on reading`` when one flips it."""
ORIGINS = ("book", "project")

_KEYS = {"id", "text", "book", "rule", "metric", "a", "b", "b_metric", "direction", "stated", "range", "abs",
         "engines", "origin", "readings"}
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
    claim = Claim(id=d.get("id", ""), text=d.get("text", ""), book=d.get("book", ""), **_fields(d, where, labels),
                  engines=None if engines is None else tuple(engines), origin=origin)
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
        base = {k: v for k, v in d.items() if k not in ("readings", "engines", "origin")}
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
        if b == 0:
            why = f"{claim.b_metric or claim.metric} of {claim.b!r} is 0: no relative change"
            return "not applicable", measured, why
        r = (b - a) / abs(b) if claim.direction == "lower" else (a - b) / abs(b)  # type: ignore[operator]
        measured["relative"] = r
        ok = r > claim.margin if claim.rule == "direction" else lo * claim.stated <= r <= hi * claim.stated  # type: ignore[operator]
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
        rule could not be decided), ``flipped_by`` (the readings whose decided verdict differs) and
        ``outcome`` (:data:`OUTCOMES`: the verdict, or ``depends on reading``).
    """
    if verdict == "not applicable":
        return {"summary": "not applicable", "flipped_by": [], "outcome": "not applicable"}
    decided = {n: v for n, v in readings.items() if v != "not applicable"}
    flips = [n for n, v in decided.items() if v != verdict]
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


def headline(outcomes: list[str]) -> dict[str, int]:
    """How many claims fall in each of :data:`OUTCOMES` (the count at the top of a chapter's results)."""
    return {o: sum(1 for x in outcomes if x == o) for o in OUTCOMES}


__all__ = ["Claim", "DIRECTION_MARGIN", "ORIGINS", "OUTCOMES", "READING_KEYS", "RULES", "Reading", "SIZE_BAND",
           "VERDICTS", "decide", "evaluate", "headline", "metric_value", "parse_claim", "summarize"]
