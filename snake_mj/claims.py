"""The book's claims as data, and the fixed rules that decide them from measured metrics.

A claim (one ``[[claims]]`` table of a study file, ``snake_mj/scenarios/studies/*.toml``) names a
metric of ``metrics.json`` (``final_cm.0`` indexes a list), the run(s) it is measured on (by run
label) and a rule. The rules are fixed before any run and stated in the README:

- ``direction`` (``direction = "lower" | "higher"``): a is lower (higher) than b by more than
  5 % of |b|: r = (b − a)/|b| (lower) or (a − b)/|b| (higher) > 0.05 → ``confirmed``, else
  ``refuted``.
- ``size`` (a stated relative change, "about 33 % lower"): the same r lies within half to one and
  a half times the stated size.
- ``about`` (a stated value, "about 13 mm"): a / stated lies within [0.5, 1.5].
- ``ratio`` (a stated ratio, "comparable", "identical range" = 1): a / b lies within half to one
  and a half times the stated ratio.
- ``range`` (a stated interval read off a figure, "x ≈ 3-3.5 m"): lo ≤ a ≤ hi.

``abs = true`` compares magnitudes (|mean ṽ_t| for "better velocity tracking"). A claim is
``not applicable`` on an engine when a run it needs did not complete (not implemented, diverged,
failed) or its metric is null; the reason is recorded with the verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from snake_mj.errors import ScenarioError

RULES = ("direction", "size", "about", "ratio", "range")
DIRECTION_MARGIN = 0.05
"""A direction holds when it holds by more than 5 % (issue 11)."""
SIZE_BAND = (0.5, 1.5)
"""A stated size holds when the measured one lies within half to one and a half times it."""
VERDICTS = ("confirmed", "refuted", "not applicable")

_KEYS = {"id", "text", "book", "rule", "metric", "a", "b", "direction", "stated", "range", "abs", "engines"}
_NEEDS = {"direction": ("b", "direction"), "size": ("b", "direction", "stated"), "about": ("stated",),
          "ratio": ("b", "stated"), "range": ("range",)}


@dataclass(frozen=True)
class Claim:
    """One claim of a chapter (see the module docstring for the fields' meaning)."""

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

    def rule_dict(self) -> dict[str, Any]:
        d = {"rule": self.rule, "metric": self.metric, "a": self.a}
        for k in ("b", "direction", "stated", "range"):
            v = getattr(self, k)
            if v is not None:
                d[k] = list(v) if isinstance(v, tuple) else v
        if self.abs:
            d["abs"] = True
        return d

    def rule_text(self) -> str:
        m = f"|{self.metric}|" if self.abs else self.metric
        if self.rule == "direction":
            return f"{m}: {self.a} {self.direction} than {self.b} by > {DIRECTION_MARGIN:.0%}"
        if self.rule == "size":
            return f"{m}: {self.a} {self.direction} than {self.b} by {SIZE_BAND[0]}-{SIZE_BAND[1]} × {self.stated:.0%}"
        if self.rule == "about":
            return f"{m} of {self.a} within {SIZE_BAND[0]}-{SIZE_BAND[1]} × {self.stated:g}"
        if self.rule == "ratio":
            return f"{m}: {self.a}/{self.b} within {SIZE_BAND[0]}-{SIZE_BAND[1]} × {self.stated:g}"
        return f"{m} of {self.a} in [{self.range[0]:g}, {self.range[1]:g}]"  # type: ignore[index]


def parse_claim(d: dict[str, Any], where: str, labels: set[str]) -> Claim:
    """A :class:`Claim` from its TOML table; errors name ``where.key``."""
    for k in d:
        if k not in _KEYS:
            raise ScenarioError(f"{where}.{k}", f"unknown key (keys: {sorted(_KEYS)})")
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
    if "direction" in d and d["direction"] not in ("lower", "higher"):
        raise ScenarioError(f"{where}.direction", f"{d['direction']!r}: must be 'lower' or 'higher'")
    stated = d.get("stated")
    if stated is not None and (isinstance(stated, bool) or not isinstance(stated, (int, float)) or stated == 0
                               or not math.isfinite(stated)):
        raise ScenarioError(f"{where}.stated", f"{stated!r}: must be a finite non-zero number")
    rng = d.get("range")
    if rng is not None:
        if not (isinstance(rng, list) and len(rng) == 2 and all(isinstance(x, (int, float)) for x in rng)
                and rng[0] <= rng[1]):
            raise ScenarioError(f"{where}.range", f"{rng!r}: must be [lo, hi] with lo <= hi")
        rng = (float(rng[0]), float(rng[1]))
    engines = d.get("engines")
    return Claim(id=d["id"], text=d["text"], book=d["book"], rule=rule, metric=d["metric"], a=d["a"], b=d.get("b"),
                 direction=d.get("direction"), stated=None if stated is None else float(stated), range=rng,
                 abs=bool(d.get("abs", False)), engines=None if engines is None else tuple(engines))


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
    """(verdict, measured figures, reason) of one claim on one engine.

    ``runs`` maps a run label to ``{"status": ..., "reason": ..., "metrics": {...}}``.
    """
    if claim.engines is not None and engine not in claim.engines:
        return "not applicable", {}, f"the claim is about {list(claim.engines)} only"
    values: dict[str, float] = {}
    for role in ("a", "b"):
        label = getattr(claim, role)
        if label is None:
            continue
        run = runs.get(label)
        if run is None or run.get("status") != "completed":
            why = "not run" if run is None else f"{run.get('status')}: {run.get('reason') or ''}".rstrip(": ")
            return "not applicable", {}, f"run {label!r} {why}"
        v = metric_value(run["metrics"], claim.metric)
        if v is None:
            return "not applicable", {}, f"{claim.metric} of {label!r} is null"
        values[role] = abs(v) if claim.abs else v
    a, b = values["a"], values.get("b")
    measured: dict[str, Any] = {claim.a: a}
    if b is not None:
        measured[claim.b] = b  # type: ignore[index]
    lo, hi = SIZE_BAND
    if claim.rule in ("direction", "size"):
        if b == 0:
            return "not applicable", measured, f"{claim.metric} of {claim.b!r} is 0: no relative change"
        r = (b - a) / abs(b) if claim.direction == "lower" else (a - b) / abs(b)  # type: ignore[operator]
        measured["relative"] = r
        ok = r > DIRECTION_MARGIN if claim.rule == "direction" else lo * claim.stated <= r <= hi * claim.stated  # type: ignore[operator]
    elif claim.rule == "about":
        q = a / claim.stated  # type: ignore[operator]
        measured["ratio_to_stated"] = q
        ok = lo <= q <= hi
    elif claim.rule == "ratio":
        if b == 0:
            return "not applicable", measured, f"{claim.metric} of {claim.b!r} is 0: no ratio"
        q = a / b  # type: ignore[operator]
        measured["ratio"] = q
        ok = lo * claim.stated <= q <= hi * claim.stated  # type: ignore[operator]
    else:
        ok = claim.range[0] <= a <= claim.range[1]  # type: ignore[index]
    return ("confirmed" if ok else "refuted"), measured, ""


__all__ = ["Claim", "DIRECTION_MARGIN", "RULES", "SIZE_BAND", "VERDICTS", "evaluate", "metric_value", "parse_claim"]
