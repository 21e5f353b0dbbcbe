"""The values the chapter studies read off the book's figures, and the book's relations they must keep.

The readings are data (``snake_mj/scenarios/studies/readings.toml``, one table per value: the
figure, its caption, its axes' tick labels, the value read and how, and what an earlier reading said
when it was corrected). A claim that tests a reading names it (``reading = "<id>"``); the site's
readings page (``docs/readings.md``) is :func:`markdown` of the file.

Two readings of one run must agree with each other through the book's own relations
(:func:`relations`):

- distance ≈ ∫ v_t dt: a path ending at displacement d after T s moved at a mean v_t ≥ d / T, so
  its ṽ_t is at least d / T − v_ref;
- λ̇ = K |ṽ_t| at a moving equilibrium (the velocity loops drive λ̇ + K ṽ_t to 0).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.scenarios import catalog_dir

QUANTITIES = {"final_x_m": "m", "final_y_m": "m", "progress_m": "m", "vt_error_mps": "m/s",
              "gait_frequency_radps": "rad/s"}
"""What a reading may read, and its unit."""
_KEYS = {"id", "figure", "caption", "run", "axes", "quantity", "value", "how", "gain", "duration_s",
         "speed_ref_mps", "changed"}
_OPTIONAL = {"was"}
PATH_STRETCH = 1.05
"""The largest ratio of a path's length to its displacement the distance relation allows: the book's
paths turn once, from heading 0 to θ_ref, and undulate about a straight line (see the data file's
header for the measured ratio on the analytic engine's runs)."""


@dataclass(frozen=True)
class Reading:
    """One value read off a figure (see the module docstring and the data file's header)."""

    id: str
    figure: str
    caption: str
    run: str
    axes: str
    quantity: str
    value: tuple[float, float]
    how: str
    gain: float
    duration_s: float
    speed_ref_mps: float
    changed: str
    was: tuple[float, float] | None = None
    """The value an earlier reading gave, when it was corrected (the test shows why)."""

    @property
    def anchor(self) -> str:
        """The reading's anchor on the readings page."""
        return self.id.replace(".", "")


def readings_path() -> Path:
    return catalog_dir() / "studies" / "readings.toml"  # beside the studies that cite it


def load(path: Path | None = None) -> dict[str, Reading]:
    """Every reading by id (strict keys; errors name the reading and the key)."""
    path = path or readings_path()
    out: dict[str, Reading] = {}
    for i, d in enumerate(tomllib.loads(path.read_text()).get("readings", [])):
        where = f"readings[{i}]"
        for k in d:
            if k not in _KEYS | _OPTIONAL:
                raise ScenarioError(f"{where}.{k}", f"unknown key (keys: {sorted(_KEYS | _OPTIONAL)})")
        missing = _KEYS - set(d)
        if missing:
            raise ScenarioError(where, f"missing keys {sorted(missing)}")
        if d["quantity"] not in QUANTITIES:
            raise ScenarioError(f"{where}.quantity", f"{d['quantity']!r}: must be one of {sorted(QUANTITIES)}")
        lo, hi = d["value"]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ScenarioError(f"{where}.value", f"{d['value']!r}: must be [lo, hi] with lo <= hi")
        if d["id"] in out:
            raise ScenarioError(f"{where}.id", f"{d['id']!r} twice")
        was = tuple(float(v) for v in d["was"]) if "was" in d else None
        out[d["id"]] = Reading(**{**d, "value": (float(lo), float(hi)), "was": was})
    return out


def _interval_of(r: Reading, others: list[Reading]) -> dict[str, tuple[float, float]]:
    """The intervals other readings of the same run imply for this one's quantity."""
    implied: dict[str, tuple[float, float]] = {}
    T, v_ref, K = r.duration_s, r.speed_ref_mps, r.gain
    x = next((o for o in others if o.quantity == "final_x_m"), None)
    y = next((o for o in others if o.quantity == "final_y_m"), None)
    vt = next((o for o in others if o.quantity == "vt_error_mps"), None)
    if r.quantity == "vt_error_mps" and x is not None:
        # displacement from the end point; |y| unread: between 0 and x (a path that starts along +x and
        # turns to θ_ref = −π/4 ends with |y| < x)
        ylo, yhi = (abs(y.value[1]), abs(y.value[0])) if y is not None else (0.0, x.value[1])
        dmin, dmax = math.hypot(x.value[0], min(ylo, yhi)), math.hypot(x.value[1], max(ylo, yhi))
        implied["distance ≈ ∫ v_t dt"] = (dmin / T - v_ref, PATH_STRETCH * dmax / T - v_ref)
    if r.quantity == "gait_frequency_radps" and vt is not None:
        implied["λ̇ = K |ṽ_t|"] = (K * abs(vt.value[1]), K * abs(vt.value[0]))
    if r.quantity == "vt_error_mps" and any(o.quantity == "gait_frequency_radps" for o in others):
        lam = next(o for o in others if o.quantity == "gait_frequency_radps")
        implied["ṽ_t = −λ̇ / K"] = (-lam.value[1] / K, -lam.value[0] / K)
    return implied


def agrees(value: tuple[float, float], implied: tuple[float, float]) -> bool:
    """A reading agrees with what a relation implies when it holds the middle of the implied interval
    (the other figure's value carried through the relation): overlapping at an edge is not agreeing."""
    return value[0] <= 0.5 * (implied[0] + implied[1]) <= value[1]


def relations(readings: dict[str, Reading]) -> list[dict[str, Any]]:
    """Each reading against what the other readings of its run imply through the book's relations:
    ``{"id", "relation", "implied": [lo, hi], "value": [lo, hi], "agrees", "was_agrees"}``
    (:func:`agrees`; ``was_agrees``: the same for the value an earlier reading gave, None if none)."""
    out = []
    for r in readings.values():
        others = [o for o in readings.values() if o.run == r.run and o.id != r.id]
        for rel, (lo, hi) in _interval_of(r, others).items():
            lo, hi = min(lo, hi), max(lo, hi)
            out.append({"id": r.id, "relation": rel, "implied": [lo, hi], "value": list(r.value),
                        "agrees": agrees(r.value, (lo, hi)),
                        "was_agrees": None if r.was is None else agrees(r.was, (lo, hi))})
        if r.quantity == "progress_m":  # a bound, not a second figure: the loop never outruns v_ref
            bound = (0.0, r.speed_ref_mps * r.duration_s)
            out.append({"id": r.id, "relation": "progress ≤ v_ref T", "implied": list(bound), "value": list(r.value),
                        "agrees": bound[0] <= r.value[0] and r.value[1] <= bound[1], "was_agrees": None})
    return out


def markdown(readings: dict[str, Reading], claims: dict[str, list[str]]) -> str:
    """The readings page: per reading its figure, caption, axes, value, how it was read, what changed,
    the claims that test it (``claims``: reading id → claim ids) and the relations it was checked by."""
    rel = relations(readings)
    lines = ["# Figure readings", "",
             "The values the chapter studies read off the book's figures. The figures did not survive the "
             "extraction of the book's text; their axes' tick labels did, and each reading names them. A value "
             "is read where a tick bounds it, or, where a curve's level is not legible, from the book's own "
             "relations between two figures of one run: distance ≈ ∫ v_t dt, and λ̇ = K |ṽ_t| at a moving "
             "equilibrium (every velocity loop of the book drives λ̇ + K ṽ_t to zero). `tests/test_readings.py` "
             "checks every reading against the others of its run by these relations; the data is "
             "`snake_mj/scenarios/studies/readings.toml`, and this page is generated from it "
             "(`scripts/readings_page.py`).", ""]
    for r in readings.values():
        unit = QUANTITIES[r.quantity]
        used = ", ".join(f"`{c}`" for c in claims.get(r.id, [])) or "none (it checks the others)"
        lines += [f"## {r.figure}: {r.caption} — {r.run} {{#{r.anchor}}}", "",
                  f"- **Reading** `{r.id}`: {r.quantity} ∈ [{r.value[0]:g}, {r.value[1]:g}] {unit}",
                  f"- **Axes** (tick labels as extracted): {r.axes}",
                  f"- **How it is read**: {r.how}",
                  f"- **Run**: {r.duration_s:g} s, v_ref = {r.speed_ref_mps:g} m/s, velocity-loop gain K = {r.gain:g}",
                  f"- **Claims that test it**: {used}"]
        for x in (x for x in rel if x["id"] == r.id):
            ok = "agrees" if x["agrees"] else "**disagrees**"
            was = "" if x["was_agrees"] is None else \
                f" (the earlier reading [{r.was[0]:g}, {r.was[1]:g}] {'agreed' if x['was_agrees'] else 'did not'})"
            lines.append(f"- **Checked by** {x['relation']}: implies [{x['implied'][0]:.3g}, {x['implied'][1]:.3g}] "
                         f"{unit}; {ok}{was}")
        if r.changed:
            lines.append(f"- **Changed**: {r.changed}")
        lines.append("")
    return "\n".join(lines)


__all__ = ["PATH_STRETCH", "QUANTITIES", "Reading", "agrees", "load", "markdown", "readings_path", "relations"]
