"""The board's words: what ``leaderboard.md`` and the results page say about each task, generated
from the board's data (``leaderboard.json``) so that the page explains itself.

Per task: the score's formula with the task's numbers and the trade it states
(:func:`formula_lines`); per engine, the ranked table with each row's score decomposed into its
terms and the ties marked (:func:`panel_lines`), what each "why not" means (:func:`why_not_lines`)
and one sentence on what decided the ranking (:func:`decided`). Across tasks: the IQM over every
(seed, task) run with the probability of improvement between neighbours (:func:`across_lines`).
"""

from __future__ import annotations

from typing import Any

from snake_mj.experiments.score import GAIT_FORMED_RAD
from snake_mj.outputs.text import fmt, table

TERM_NAMES = {"progress": "P", "heading": "H", "effort": "cτ", "tracking": "heading"}


def _version(task: dict[str, Any]) -> int:
    return int(task.get("score", {}).get("version", 1))


def formula_lines(task: dict[str, Any]) -> list[str]:
    """The task's success rule (at the board's duration) and score, with its numbers."""
    sc, rule = task.get("score", {}), task.get("success_at_duration") or task.get("success", {})
    v_ref = task.get("v_ref_mps")
    dur = rule.get("duration_s", 60.0)
    key = "min_progress_m" if "min_progress_m" in rule else "min_distance_m"
    what = "progress along θ_ref" if key == "min_progress_m" else "distance (any direction)"
    released = rule.get(f"released_{key}", rule.get(key))
    per = (f" ({fmt(released)} m per {fmt(rule.get('reference_duration_s', 60.0))} s)"
           if dur != rule.get("reference_duration_s", dur) else "")
    gate = [f"{what} ≥ {fmt(rule.get(key))} m in {fmt(dur)} s{per}"]
    if key == "min_progress_m":
        gate.append(f"the gait formed (‖h‖ below {GAIT_FORMED_RAD:g} rad at least once)")
    gate.append(f"RMS θ̃_n ≤ {fmt(rule.get('max_rms_head_angle_error_rad'))} rad after settling")
    if rule.get("inside_channel"):
        gate.append("every link inside the channel")
    lines = [f"**Success**: {'; '.join(gate)}. A run that fails scores 0.", ""]
    if _version(task) == 2:
        c, hs = sc["torque_price_per_nm"], sc["head_scale_rad"]
        lines += [f"**Score** (version 2) = max(0, P · H − {fmt(c)} · mean ‖τ‖), with P = max(0, 1 − |s − 1|), "
                  f"s = (speed of progress along θ_ref) / {fmt(v_ref)} m/s, H = exp(−RMS θ̃_n / {fmt(hs)} rad), "
                  f"over the settling window. **The trade**: effort costs {fmt(c)} score per N m of mean torque, "
                  f"so a law Δs·v_ref slower ranks above a faster one only by saving more than Δs · H / {fmt(c)}"
                  f" = {fmt(1 / c)} Δs · H N m (10 % of v_ref at H = 1: {fmt(0.1 / c)} N m).", ""]
    else:
        lines += [f"**Score** (version 1, retired) = 0.4 exp(−RMS θ̃_n / {fmt(sc.get('head_scale_rad'))} rad) + "
                  f"0.4 max(0, 1 − |mean v_t − v_ref| / v_ref) + 0.2 exp(−mean ‖τ‖ / "
                  f"{fmt(sc.get('torque_scale_nm'))} N m).", ""]
    return lines


def _cls(reason: str) -> str:
    return reason.split(":")[0].strip()


def failure_counts(runs: list[dict[str, Any]]) -> dict[str, int]:
    """How many runs failed for each reason's class (the words before its colon)."""
    out: dict[str, int] = {}
    for r in runs:
        if not r.get("success"):
            c = _cls(r.get("why") or r.get("reason") or "failed")
            out[c] = out.get(c, 0) + 1
    return out


def _why_cell(row: dict[str, Any]) -> str:
    counts = row.get("failure_counts") or {}
    return "; ".join(f"{k} ({n}/{row['n_seeds']})" for k, n in counts.items())


def _decomposition(row: dict[str, Any], task: dict[str, Any]) -> list[str]:
    """The row's mean terms over its successful seeds, as the score's formula adds them."""
    t, m = row.get("terms") or {}, row.get("metrics") or {}
    if not t:
        return ["–", "–", "–"]
    if _version(task) == 2:
        v_ref = task.get("v_ref_mps")
        s = m.get("progress_speed_mps")
        ratio = f" (s {fmt(s / v_ref, 2)})" if s is not None and v_ref else ""
        head = m.get("rms_head_angle_error_rad")
        tau = m.get("mean_torque_norm_nm")
        return [f"{fmt(t.get('progress'))}{ratio}", f"{fmt(t.get('heading'))} ({fmt(head, 2)} rad)",
                f"{fmt(t.get('effort'))} ({fmt(tau, 2)} N m)"]
    return [fmt(t.get("tracking")), fmt(t.get("progress")), fmt(t.get("effort"))]


def panel_lines(rows: list[dict[str, Any]], task: dict[str, Any]) -> list[str]:
    """One (task, engine)'s ranked table: rank (``=`` where tied with the row above), IQM [95 %],
    mean score, success (Wilson 95 %), the terms, P(row > next), why not."""
    v2 = _version(task) == 2
    head = ["rank", "controller", "IQM [95 % CI]", "mean", "success [95 % CI]",
            *(("P (s = speed/v_ref)", "H (RMS θ̃_n)", "cτ (mean ‖τ‖)") if v2 else ("tracking", "progress", "effort")),
            "P(above next)", "µs/step", "why not"]
    body = []
    for r in rows:
        lo, hi = r.get("success_wilson") or (None, None)
        p = r.get("p_above_next")
        body.append([f"{'=' if r.get('tied_with_above') else ''}{r.get('rank', '')}", r["controller"],
                     f"{fmt(r.get('iqm'))} [{fmt(r.get('iqm_lo'))}, {fmt(r.get('iqm_hi'))}]", fmt(r.get("score_mean")),
                     f"{r.get('successes', 0)}/{r.get('n_seeds', 0)} [{fmt(lo, 2)}, {fmt(hi, 2)}]",
                     *_decomposition(r, task), f"{fmt(p[0], 2)} [{fmt(p[1], 2)}, {fmt(p[2], 2)}]" if p else "–",
                     fmt((r.get("metrics") or {}).get("controller_us_per_step"), 2), _why_cell(r)])
    return table(head, body)


WHY_NOT = {
    "stalled": "less progress along θ_ref than the success rule asks (a run that does not move scores 0)",
    "gait never formed": f"‖h‖, the gait's constraint error, never went below {GAIT_FORMED_RAD:g} rad: the body "
                         "never took the gait's shape, however far it drifted",
    "heading not held": "the RMS heading error after settling is above the rule's bound",
    "heading error undefined": "the run has no settled heading error (too short a window)",
    "a link left the channel": "a link crossed a wall of the channel",
    "run diverged": "the simulation stopped: its state went non-finite or out of bounds (the run keeps what it "
                    "computed up to there)",
    "run failed": "the run raised an error (its reason is in its run folder)",
}
"""What each "why not" class means (the board's legend)."""


def why_not_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The legend of the "why not" classes that occur in ``rows``."""
    seen = dict.fromkeys(k for r in rows for k in (r.get("failure_counts") or {}))
    if not seen:
        return []
    items = [f"*{k}*: {WHY_NOT.get(k, 'see the run folder')}" for k in seen]
    return ["Why not: " + "; ".join(items) + ".", ""]


def _spread(rows: list[dict[str, Any]], term: str) -> tuple[float, float] | None:
    xs = [r["terms"][term] for r in rows if (r.get("terms") or {}).get(term) is not None]
    return (min(xs), max(xs)) if xs else None


def _order_agreement(rows: list[dict[str, Any]], term: str, sign: float) -> int:
    """How many neighbour pairs of the ranked, scoring rows the term orders as the score does."""
    return sum(sign * (a["terms"][term] - b["terms"][term]) >= 0 for a, b in zip(rows, rows[1:], strict=False))


def decided(rows: list[dict[str, Any]], task: dict[str, Any]) -> str:
    """One sentence on what decided a (task, engine)'s ranking, from its rows (ranked)."""
    if not rows:
        return ""
    scoring = [r for r in rows if r.get("terms")]
    lead = rows[0]
    if not scoring:
        why = "; ".join(f"{k} ({n})" for k, n in _sum_counts(rows).items())
        return f"No controller succeeded on any seed ({why}): every score is 0 and the order is alphabetical."
    parts = [f"{lead['controller']} leads (IQM {fmt(lead.get('iqm'))})"]
    tied = [r["controller"] for r in rows[1:] if r.get("rank") == lead.get("rank")]
    if tied:
        parts[0] += f", tied with {', '.join(tied)} (overlapping intervals)"
    later_ties = [(a["controller"], b["controller"]) for a, b in zip(rows, rows[1:], strict=False)
                  if b.get("tied_with_above") and b.get("rank") != lead.get("rank")]
    if later_ties:
        parts.append("also tied: " + ", ".join(f"{b} with {a}" for a, b in later_ties))
    if _version(task) == 2 and len(scoring) > 1:
        spans = {t: _spread(scoring, t) for t in ("progress", "heading", "effort")}
        agree = {t: _order_agreement(scoring, t, -1.0 if t == "effort" else 1.0) for t in spans}
        best = max(spans, key=lambda t: (agree[t], spans[t][1] - spans[t][0] if spans[t] else 0))
        pairs = len(scoring) - 1
        desc = {"progress": "progress P", "heading": "heading H", "effort": "effort cτ"}
        parts.append(f"the order follows {desc[best]} in {agree[best]} of {pairs} neighbour pairs (spread over the "
                     "scoring rows: " + ", ".join(f"{TERM_NAMES[t]} {fmt(s[0], 2)}-{fmt(s[1], 2)}"
                                                  for t, s in spans.items() if s) + ")")
        slow = _slower_above_faster(scoring, task)
        if slow:
            parts.append(slow)
    zeros = [r for r in rows if not r.get("successes")]
    if zeros:
        why = "; ".join(sorted(_sum_counts(zeros)))
        parts.append(f"{', '.join(r['controller'] for r in zeros)} scored 0 on every seed ({why})")
    return "What decided: " + "; ".join(parts) + "."


def _sum_counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in rows:
        for k, n in (r.get("failure_counts") or {}).items():
            out[k] = out.get(k, 0) + n
    return out


SPEED_RESOLUTION = 0.01
"""Two progress speeds differ when they differ by more than this fraction of v_ref (P's own
resolution on the page: 0.01)."""


def _slower_above_faster(rows: list[dict[str, Any]], task: dict[str, Any]) -> str:
    """The neighbour pairs, not tied, in which a slower law ranks above a faster one, with the term
    that puts it there: the effort it saves (its torque at the task's price) or its heading."""
    c, v_ref = task["score"]["torque_price_per_nm"], task.get("v_ref_mps") or 1.0
    out = []
    for a, b in zip(rows, rows[1:], strict=False):
        ma, mb = a.get("metrics") or {}, b.get("metrics") or {}
        sa, sb = ma.get("progress_speed_mps"), mb.get("progress_speed_mps")
        if b.get("tied_with_above") or None in (sa, sb) or sb - sa <= SPEED_RESOLUTION * v_ref:
            continue
        ta, tb = ma.get("mean_torque_norm_nm"), mb.get("mean_torque_norm_nm")
        ha, hb = (a.get("terms") or {}).get("heading"), (b.get("terms") or {}).get("heading")
        gap = (b["terms"]["progress"] * hb - a["terms"]["progress"] * ha) if None not in (ha, hb) else None
        if None not in (ta, tb, gap) and gap > 0 and c * (tb - ta) > gap:  # else P·H already ranks it above
            out.append(f"{a['controller']} ranks above the faster {b['controller']} ({fmt(sa)} against {fmt(sb)} "
                       f"m/s) by saving {fmt(tb - ta)} N m of mean torque, worth {fmt(c * (tb - ta))} at {fmt(c)} "
                       "per N m")
        else:
            out.append(f"{a['controller']} ranks above the faster {b['controller']} ({fmt(sa)} against {fmt(sb)} "
                       f"m/s) by its heading (H {fmt(ha)} against {fmt(hb)})")
    return "; ".join(out)


def across_lines(across: list[dict[str, Any]]) -> list[str]:
    """Across tasks, per engine and robot: each controller's IQM over all its (seed, task) runs with
    the stratified bootstrap interval, and P(above next)."""
    out: list[str] = []
    for group in across:
        body = []
        for r in group["rows"]:
            p = r.get("p_above_next")
            body.append([f"{'=' if r.get('tied_with_above') else ''}{r['rank']}", r["controller"],
                         f"{fmt(r['iqm'])} [{fmt(r['iqm_lo'])}, {fmt(r['iqm_hi'])}]",
                         f"{fmt(p[0], 2)} [{fmt(p[1], 2)}, {fmt(p[2], 2)}]" if p else "–"])
        out += [f"**{group['engine']}, {', '.join(group['tasks'])}** ({group['n_runs']} runs per controller: "
                "seeds × tasks, the bootstrap stratified by task)", "",
                *table(["rank", "controller", "IQM [95 % CI]", "P(above next) [95 % CI]"], body)]
    return out


LEARNED_LABELS = ("PPO", "SAC")


def _is_learned(label: str) -> bool:
    return label.split(" [")[0] in LEARNED_LABELS


def _reason(a: dict[str, Any], b: dict[str, Any], task: dict[str, Any]) -> str:
    """Why row ``a`` scores above or below row ``b``, read from their runs: speed (P), heading (H),
    torque (the cost) and saturation."""
    ma, mb, ta, tb = a.get("metrics") or {}, b.get("metrics") or {}, a.get("terms") or {}, b.get("terms") or {}
    v_ref = task.get("v_ref_mps") or 1.0
    parts = []
    sa, sb = ma.get("progress_speed_mps"), mb.get("progress_speed_mps")
    if sa is not None and sb is not None:
        parts.append(f"speed {fmt(sa / v_ref, 2)} against {fmt(sb / v_ref, 2)} of v_ref")
    if ta.get("heading") is not None and tb.get("heading") is not None:
        ha, hb = ma.get("rms_head_angle_error_rad"), mb.get("rms_head_angle_error_rad")
        parts.append(f"H {fmt(ta['heading'], 2)} against {fmt(tb['heading'], 2)} (RMS θ̃_n {fmt(ha, 2)} against "
                     f"{fmt(hb, 2)} rad)")
    qa, qb = ma.get("mean_torque_norm_nm"), mb.get("mean_torque_norm_nm")
    parts.append(f"mean ‖τ‖ {fmt(qa, 2)} against {fmt(qb, 2)} N m")
    sat_a, sat_b = ma.get("torque_saturation_fraction"), mb.get("torque_saturation_fraction")
    if sat_a is not None and sat_b is not None:
        parts.append(f"saturated {sat_a:.0%} against {sat_b:.0%} of the steps")
    if not a.get("successes"):
        parts.insert(0, "it fails every seed (" + "; ".join(a.get("failure_counts") or {}) + ")")
    return ", ".join(parts)


def learned_lines(result: dict[str, Any]) -> list[str]:
    """Where a learned policy beats the book's best law on a (task, engine) or loses to it, and
    why, read from the runs (the board's rows "PPO" and "SAC")."""
    out = []
    tasks = {t["name"]: t for t in result.get("tasks", [])}
    for (task, engine) in dict.fromkeys((r["task"], r["engine"]) for r in result.get("rows", [])):
        rows = [r for r in result["rows"] if r["task"] == task and r["engine"] == engine]
        learned = [r for r in rows if _is_learned(r["controller"])]
        book = [r for r in rows if not _is_learned(r["controller"])]
        if not learned or not book:
            continue
        best = book[0]  # ranked: the book's first row
        for r in learned:
            verb = "ties with" if _overlap(r, best) else ("beats" if r["iqm"] > best["iqm"] else "loses to")
            out.append(f"- **{task}, {engine}**: {r['controller']} (IQM {fmt(r['iqm'])}) {verb} the book's best "
                       f"{best['controller']} ({fmt(best['iqm'])}): {_reason(r, best, tasks[task])}.")
    return out + [""] if out else []


def _overlap(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return not (a["iqm_hi"] < b["iqm_lo"] or b["iqm_hi"] < a["iqm_lo"])


def transfer_lines(result: dict[str, Any]) -> list[str]:
    """The sim-to-sim gap per task: each learned policy's IQM on the engine it was trained on and
    on the other, and the book's laws' IQM on both engines (designed on the analytic model)."""
    out = []
    for t in result.get("tasks", []):
        rows = {(r["controller"], r["engine"]): r for r in result.get("rows", []) if r["task"] == t["name"]}
        body = []
        for (ctrl, engine), r in rows.items():
            if engine != "analytic":
                continue
            other = rows.get((ctrl, "mujoco"))
            trained = ctrl.split("[trained on ")[1].rstrip("]") if "[trained on " in ctrl else "– (the book's model)"
            a, m = r["iqm"], other["iqm"] if other else None
            gap = None if m is None else (m - a if trained != "mujoco" else a - m)
            body.append([ctrl, trained, fmt(a), fmt(m), fmt(gap)])
        if body:
            out += [f"**{t['name']}**: IQM on each engine; the gap is the score on the other engine minus the score on "
                    "the engine a policy was trained on (the analytic model for the book's laws).", "",
                    *table(["controller", "trained on", "analytic", "MuJoCo", "gap"], body)]
    return out


def tuned_lines(result: dict[str, Any]) -> list[str]:
    """A board of book and tuned gains (``--gains both`` or ``all``): per task, engine and law, the
    book's, the tuned and the hand-tuned rows' IQM, and whether the tuned row is at least the
    book's and the hand-tune's (above it, or tied: the intervals overlap)."""
    def base(label: str) -> tuple[str, str]:
        return (label.rsplit(" [", 1)[0], label.rsplit(" [", 1)[1].rstrip("]")) if " [" in label else (label, "")

    out = []
    for t in result.get("tasks", []):
        body = []
        for e in result.get("engines", []):
            rows = {base(r["controller"]): r for r in result.get("rows", []) if r["task"] == t["name"]
                    and r["engine"] == e}
            for law in dict.fromkeys(k[0] for k in rows if k[1] == "tuned"):
                tuned, book, hand = rows.get((law, "tuned")), rows.get((law, "book")), rows.get((law, "hand"))

                def at_least(a, b) -> str:
                    if b is None:
                        return "–"
                    return "yes" if a["iqm"] >= b["iqm"] else ("tied" if _overlap(a, b) else "**no**")

                body.append([law, e, fmt(book["iqm"]) if book else "–", fmt(tuned["iqm"]),
                             fmt(hand["iqm"]) if hand else "–", at_least(tuned, book), at_least(tuned, hand)])
        if body:
            out += [f"**{t['name']}**: IQM on the held-out seeds; \"at least\" is the tuned row's IQM against the "
                    "other's (tied: their intervals overlap).", "",
                    *table(["law", "engine", "book", "tuned", "hand-tune", "tuned ≥ book", "tuned ≥ hand-tune"], body)]
    return out


def task_lines(result: dict[str, Any], task: dict[str, Any], heading: str = "###") -> list[str]:
    """Everything the board says about one task: formula, then per engine the decided sentence,
    the ranked table and the legend of its "why not"."""
    lines = [*formula_lines(task)]
    for e in result.get("engines", []):
        rows = [r for r in result.get("rows", []) if r["task"] == task["name"] and r["engine"] == e]
        if rows:
            lines += [f"{heading} {e}", "", decided(rows, task), "", *panel_lines(rows, task), *why_not_lines(rows)]
    return lines


def reused_note(result: dict[str, Any]) -> str:
    """How many of a board's runs it took from earlier boards of the same code, for its page's
    settings line (:mod:`snake_mj.experiments.board_reuse`), or nothing."""
    n = result.get("reused_runs") or 0
    return f" ({n} of {len(result.get('runs', []))} runs reused from earlier boards of the same code)" if n else ""


__all__ = ["LEARNED_LABELS", "TERM_NAMES", "WHY_NOT", "across_lines", "decided", "failure_counts", "formula_lines",
           "learned_lines", "panel_lines", "reused_note", "task_lines", "transfer_lines", "tuned_lines",
           "why_not_lines"]
