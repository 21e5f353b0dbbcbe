"""The board's statistics (snake_mj/experiments/board_stats.py, by rliable) and its words
(snake_mj/experiments/board_text.py): seeded intervals that repeat, rliable's own estimators, ties
by overlapping intervals, and the sentence on what decided a ranking."""

from __future__ import annotations

import numpy as np
import pytest

from snake_mj.experiments import board_stats, board_text

RNG = np.random.default_rng(7)
A = RNG.uniform(0.3, 0.6, 10)
B = RNG.uniform(0.2, 0.5, 10)


def test_intervals_repeat_whatever_numpys_global_generator_holds() -> None:
    """rliable's bootstrap draws from numpy's global generator; board_stats seeds it per call from
    the call's name and restores it: the same call gives the same interval after any global state,
    and the caller's generator is left as it was."""
    np.random.seed(1)
    first = board_stats.iqm(A, "task/C1/analytic"), board_stats.probability_of_improvement(A, B, "x")
    np.random.seed(99)
    np.random.random(17)
    state = np.random.get_state()
    second = board_stats.iqm(A, "task/C1/analytic"), board_stats.probability_of_improvement(A, B, "x")
    assert first == second
    after = np.random.get_state()
    assert all(np.array_equal(np.asarray(u), np.asarray(v)) for u, v in zip(state, after, strict=True))
    assert board_stats.iqm(A, "another name") != first[0]  # the name is the seed


def test_point_estimates_are_rliables() -> None:
    """The IQM is rliable's aggregate_iqm and lies in its interval; the probability of improvement is
    rliable's Mann-Whitney form (metrics.probability_of_improvement), per task and averaged over
    tasks of a runs × tasks array."""
    from rliable import metrics  # here, not at the top: 1 s of every worker's collection

    point, lo, hi = board_stats.iqm(A, "a")
    assert point == pytest.approx(metrics.aggregate_iqm(A.reshape(-1, 1))) and lo <= point <= hi
    x, y = RNG.random((10, 3)), RNG.random((10, 3))
    x[0, 0] = y[0, 0]  # a tie counts half
    assert board_stats.mann_whitney(x, y) == pytest.approx(metrics.probability_of_improvement(x, y))
    p, plo, phi = board_stats.probability_of_improvement(A, B, "ab")
    assert p == pytest.approx(metrics.probability_of_improvement(A.reshape(-1, 1), B.reshape(-1, 1)))
    assert plo <= p <= phi
    assert board_stats.probability_of_improvement(A, A, "same")[0] == pytest.approx(0.5)
    for size in (1, 4, 7, 10, 20):
        z = RNG.random((size, 2))
        assert board_stats.interquartile_mean(z) == pytest.approx(metrics.aggregate_iqm(z), rel=1e-15)
    from rliable.library import score_distributions

    taus = np.linspace(0.0, 1.0, 11)
    assert np.array_equal(board_stats.fraction_above(x, taus), score_distributions(x, taus))


def test_equal_scores_give_the_mean_and_no_interval() -> None:
    assert board_stats.iqm([0.0] * 10, "zeros") == (0.0, 0.0, 0.0)
    assert board_stats.iqm([0.4], "one") == (0.4, 0.4, 0.4)


def test_wilson_interval() -> None:
    """Wilson 95 % of 0/10 is [0, 0.2775] and of 10/10 [0.7225, 1] (the textbook values)."""
    lo, hi = board_stats.wilson(0, 10)
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(0.27753, abs=1e-4)
    lo, hi = board_stats.wilson(10, 10)
    assert lo == pytest.approx(0.72247, abs=1e-4) and hi == pytest.approx(1.0)


def test_ties_are_marked_by_overlap_with_the_row_above() -> None:
    rows = [{"iqm": 0.68, "iqm_lo": 0.67, "iqm_hi": 0.69}, {"iqm": 0.675, "iqm_lo": 0.668, "iqm_hi": 0.682},
            {"iqm": 0.60, "iqm_lo": 0.58, "iqm_hi": 0.62}, {"iqm": 0.55, "iqm_lo": 0.50, "iqm_hi": 0.59}]
    board_stats.mark_ties(rows)
    assert [r["rank"] for r in rows] == [1, 1, 3, 3]
    assert [r["tied_with_above"] for r in rows] == [False, True, False, True]


def test_the_performance_profile_is_rliables_fraction_above_tau() -> None:
    x = np.array([[0.1, 0.5], [0.3, 0.7]])
    curves, bands = board_stats.performance_profile({"C": x}, np.array([0.0, 0.2, 0.6, 1.0]), "p")
    assert list(curves["C"]) == pytest.approx([1.0, 0.75, 0.25, 0.0])
    assert bands["C"].shape == (2, 4)


TASK = {"name": "t", "score": {"version": 2, "head_scale_rad": 0.01, "torque_price_per_nm": 0.005},
        "success_at_duration": {"min_progress_m": 0.1, "max_rms_head_angle_error_rad": 0.1, "duration_s": 60.0,
                                "reference_duration_s": 60.0, "released_min_progress_m": 0.1},
        "v_ref_mps": 0.07}


def _row(name: str, iqm: float, lo: float, hi: float, speed: float, torque: float, rank: int, tied: bool,
         terms: dict | None = None, successes: int = 10) -> dict:
    return {"controller": name, "iqm": iqm, "iqm_lo": lo, "iqm_hi": hi, "rank": rank, "tied_with_above": tied,
            "successes": successes, "n_seeds": 10, "success_wilson": [0.7, 1.0], "score_mean": iqm,
            "terms": terms if terms is not None else {"progress": speed / 0.07, "heading": 0.9,
                                                      "effort": 0.005 * torque},
            "metrics": {"progress_speed_mps": speed, "mean_torque_norm_nm": torque, "rms_head_angle_error_rad": 0.001},
            "failure_counts": {} if successes == 10 else {"stalled": 10 - successes}}


def test_the_decided_sentence_names_the_leader_the_ties_and_a_slower_law_above_a_faster() -> None:
    rows = [_row("C9", 0.40, 0.39, 0.41, 0.031, 5.0, 1, False), _row("C8", 0.37, 0.36, 0.38, 0.0327, 15.4, 2, False),
            _row("X", 0.0, 0.0, 0.0, 0.0, 0.0, 3, False, terms={}, successes=0)]
    text = board_text.decided(rows, TASK)
    assert text.startswith("What decided: C9 leads (IQM 0.4); the order follows")
    assert "C9 ranks above the faster C8 (0.031 against 0.0327 m/s) by saving 10.4 N m" in text
    assert "worth 0.052 at 0.005 per N m" in text
    assert "X scored 0 on every seed (stalled)" in text
    table = "\n".join(board_text.panel_lines(rows, TASK))
    assert "| 2 | C8 |" in table and "stalled (10/10)" in table
    # tied: named as such, and no claim about which term put the slower one above
    rows[1].update(rank=1, tied_with_above=True, iqm_hi=0.395)
    tied = board_text.decided(rows, TASK)
    assert "tied with C8 (overlapping intervals)" in tied and "ranks above the faster" not in tied
    assert "| =1 | C8 |" in "\n".join(board_text.panel_lines(rows, TASK))
    # a slower law above a faster one by its heading, not its effort
    rows[0]["terms"]["heading"], rows[1]["terms"]["heading"] = 1.0, 0.5
    rows[1].update(rank=2, tied_with_above=False, metrics={**rows[1]["metrics"], "mean_torque_norm_nm": 5.0})
    assert "C9 ranks above the faster C8 (0.031 against 0.0327 m/s) by its heading (H 1 against 0.5)" in \
        board_text.decided(rows, TASK)
    formula = "\n".join(board_text.formula_lines(TASK))
    assert "max(0, P · H − 0.005 · mean ‖τ‖)" in formula and "/ 0.07 m/s" in formula
    assert "more than Δs · H / 0.005 = 200 Δs · H N m" in formula


def test_the_tuned_board_says_whether_each_tuned_row_is_at_least_the_books_and_the_hand_tunes() -> None:
    def row(label, iqm, lo, hi):
        return {"task": "t", "engine": "mujoco", "controller": label, "iqm": iqm, "iqm_lo": lo, "iqm_hi": hi}

    result = {"tasks": [{"name": "t"}], "engines": ["mujoco"],
              "rows": [row("C1 [tuned]", 0.40, 0.38, 0.42), row("C1 [book]", 0.0, 0.0, 0.0),
                       row("C1 [hand]", 0.41, 0.39, 0.43), row("C4 TDC [tuned]", 0.30, 0.29, 0.31),
                       row("C4 TDC [book]", 0.38, 0.37, 0.39)]}
    text = "\n".join(board_text.tuned_lines(result))
    assert "| C1 | mujoco | 0 | 0.4 | 0.41 | yes | tied |" in text
    assert "| C4 TDC | mujoco | 0.38 | 0.3 | – | **no** | – |" in text
