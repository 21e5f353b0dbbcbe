"""The compiled channel kernels' short cuts give the bits of their full formulas (book eqs. 6.2-6.22).

Out of the wall's reach the wall loads skip the gate's and the friction law's tanh
(``_channel_kernels._tanh_at_load``), the stiffness rate skips the gate, and the RK4 reads each
angle once so that LLVM computes its cosine and sine by one ``sincos``. Each test compiles the
kernel's own text with the short cut undone (every tanh computed, the angle read twice) and
compares the two compiled forms bit for bit, on states out of contact, touching a wall, deep in it,
and with velocities that are NaN, infinite or signed zeros, for all three wall laws. The chain's
Nᵀ product, which the rhs takes three times, keeps its recurrence in registers; it is compared with
the recurrence written out in Python floats.
"""

from __future__ import annotations

import inspect
import math
import sys
import textwrap

import numba
import numpy as np
import pytest

from snake_mj.analytic import ChannelModel, PlanarModel, fast
from snake_mj.analytic import _chain_kernels as chain
from snake_mj.analytic import _channel_kernels as ck
from snake_mj.analytic import _rk4_kernel as rk
from snake_mj.analytic._layout import C_LAW
from snake_mj.params import ChannelParams, GroundFriction, RobotParams, channel_robot

WALL_LAWS = {"book": 0.0, "coulomb": 1.0, "ratchet": 2.0}


def _compiled_text(module, names: list[str], edits: list[tuple[str, str]]):
    """The functions ``names`` of ``module`` compiled from their source with ``edits`` applied,
    calling each other (undecorated and compiled afresh: no cache, no inlining)."""
    ns = dict(vars(module))
    for name in names:
        src = textwrap.dedent(inspect.getsource(getattr(module, name).py_func))
        src = "\n".join(ln for ln in src.splitlines() if not ln.startswith("@"))
        for old, new in edits:
            if old in src:
                src = src.replace(old, new)
        exec(compile(src, f"<{module.__name__}.{name}>", "exec"), ns)
        ns[name] = numba.njit(fastmath=False, error_model="numpy")(ns[name])
    return [ns[name] for name in names]


def _undone(module, names: list[str], edits: list[tuple[str, str]]):
    for old, _ in edits:  # the edit must find its line: a renamed short cut fails here, not silently
        assert any(old in inspect.getsource(getattr(module, n).py_func) for n in names), old
    return _compiled_text(module, names, edits)


def _states(rng, model: ChannelModel, count: int) -> np.ndarray:
    """Flat states (θ, p, θ̇, ṗ): along the channel, from the centre line to 0.15 m into a wall,
    a tenth of them with a velocity that is NaN, ±inf or −0.0."""
    n = model.n
    out = []
    for k in range(count):
        theta = np.pi / 2 + rng.uniform(-0.6, 0.6, n)
        px = rng.uniform(-0.15, model.channel.width + 0.15)
        x = np.concatenate([theta, [px, rng.normal()], rng.normal(scale=3.0, size=n), rng.normal(size=2)])
        if k % 10 == 9:
            x[n + 2 + rng.integers(n + 2)] = rng.choice([np.nan, np.inf, -np.inf, -0.0, 0.0])
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize("wall_law", sorted(WALL_LAWS))
def test_wall_loads_out_of_reach_are_the_full_formula(rng, wall_law: str) -> None:
    """Book eqs. 6.8-6.15: with the gate's product ≤ 0 the Hertz force is +0.0 and the friction a
    signed zero, the same bits as with every tanh computed."""
    model = ChannelModel(channel_robot(n=10), ChannelParams(wall_law=wall_law))
    prm = fast.prepare(model).prm
    assert prm[C_LAW] == WALL_LAWS[wall_law]
    _, full = _undone(ck, ["wall_loads", "channel_loads_kernel"],
                      [("near = not (cheap and -math.inf < xg < 0.0)", "near = True")])
    near = far = 0
    for x in _states(rng, model, 400):
        # μ at and past the bound of the short cut (|μ| ≤ _HALF_MAX: beyond it μ (1 − tanh) may
        # overflow, and with a zero load the full formula gives NaN; the kernel then takes every tanh)
        for mu in (0.5, 0.0, -2.0, ck._HALF_MAX, 1.5e308):
            got, want = np.empty(30), np.empty(30)
            ck.channel_loads_kernel(x, prm, mu, got)
            full(x, prm, mu, want)
            assert got.tobytes() == want.tobytes(), (x, mu, got, want)
        with np.errstate(invalid="ignore"):
            k = model.wall_contacts(x)
        near += int(np.sum(k["N_l"] != 0) + np.sum(k["N_r"] != 0))
        far += int(np.sum(k["N_l"] == 0) + np.sum(k["N_r"] == 0))
    assert near > 100 and far > 1000, (near, far)  # both branches, many times


def _laws(mu: float, normal: float, t1: float, t2: float) -> tuple[float, float, float]:
    """The three wall laws' C with their tanh factors t1 = tanh(k v), t2 = tanh(v / ε) (as in
    ``wall_loads``)."""
    return (mu * (1.0 - t1) * abs(normal), -mu * (1.0 - t1) * abs(normal) * t2, -mu * abs(normal) * t1)


def test_tanh_at_load_keeps_the_laws_products() -> None:
    """Each law's product with N = ±0.0 has the same bits with the stand-in as with tanh."""
    ys = [0.0, -0.0, 5e-324, -5e-324, 1e-300, -1e-10, 0.3, -7.0, 25.0, -1e308, math.inf, -math.inf, math.nan]
    stand_in = ck._tanh_at_load.py_func
    for y1 in ys:
        for y2 in ys:
            for mu in (0.0, 0.5, 3.0, ck._HALF_MAX):
                for normal in (0.0, -0.0):
                    want = _laws(mu, normal, math.tanh(y1), math.tanh(y2))
                    got = _laws(mu, normal, stand_in(y1, False), stand_in(y2, False))
                    assert np.array(got).tobytes() == np.array(want).tobytes(), (y1, y2, mu, normal)


def test_the_gate_out_of_reach_gives_plus_zero() -> None:
    """Book eqs. 6.8-6.9 as ``wall_loads`` computes them: for every xg = r_rub − gap in (−inf, 0)
    the gated depth is ≤ 0 (or −0.0) and P = hz δ √δ is +0.0, the short cut's value."""
    xgs = [-5e-324, -1e-310, -1e-300, -1e-9, -1e-3, -0.05, -1.0, -1e10, -1e300, -sys.float_info.max]
    for k_con in (1e-3, 1000.0, 1e300):
        for hz in (1e-3, 1.2e5, 1e300):
            for xg in xgs:
                d = xg * 0.5 * (1.0 + math.tanh(k_con * xg))
                if d < 0.0:
                    d = 0.0
                P = hz * d * math.sqrt(d)
                assert np.float64(P).tobytes() == np.float64(0.0).tobytes(), (xg, k_con, hz, P)


def test_stiffness_rate_skips_only_closed_gates(rng) -> None:
    """ChannelModel.stiffness_rate compiled: the gate's tanh only where r_rub − gap > 0."""
    model = ChannelModel(channel_robot(n=10), ChannelParams())
    prm = fast.prepare(model).prm
    (full,) = _undone(ck, ["channel_rate_kernel"], [("if xg > 0.0:", "if True:")])
    floor = float(model.hertz(1e-4))
    for x in _states(rng, model, 300):
        got, want = ck.channel_rate_kernel(x, prm, floor), full(x, prm, floor)
        assert np.float64(got).tobytes() == np.float64(want).tobytes(), x


@pytest.mark.parametrize("wall_law", ["book", "ratchet"])
def test_rk4_period_with_sincos_is_the_two_calls(rng, wall_law: str) -> None:
    """One RK4 period (book eqs. 6.23-6.24) with each angle read once, against the text that reads it
    twice (cos, then sin: two libm calls), and the planar model's period (book eq. 1.8)."""
    model = ChannelModel(channel_robot(n=10), ChannelParams(wall_law=wall_law))
    prm = fast.prepare(model).prm
    (twice,) = _undone(rk, ["rk4_hold_chain"], [
        ("th = xt[i]  # one load", "th = 0.0  # one load"),
        ("c[i] = math.cos(th)", "c[i] = math.cos(xt[i])"),
        ("s[i] = math.sin(th)", "s[i] = math.sin(xt[i])"),
    ])
    for x in _states(rng, model, 60):
        tau = rng.normal(size=9)
        for sub in (0, 1, 7):
            got = rk.rk4_hold_chain(x, tau, prm, 0.5, 0.0, 1e-3, sub)
            want = twice(x, tau, prm, 0.5, 0.0, 1e-3, sub)
            assert got.tobytes() == want.tobytes(), (x, sub)
    for law in ("viscous", "coulomb"):
        planar = fast.prepare(PlanarModel(RobotParams(n=10), GroundFriction(law=law), contact_s=0.05)).prm
        for _ in range(20):
            x = np.concatenate([rng.uniform(-3, 3, 10), rng.normal(size=2), rng.normal(size=10), rng.normal(size=2)])
            tau = rng.normal(size=9)
            for sub in (0, 3):
                got = rk.rk4_hold_chain(x, tau, planar, 0.5, 3.0, 1e-3, sub)
                want = twice(x, tau, planar, 0.5, 3.0, 1e-3, sub)
                assert got.tobytes() == want.tobytes(), (law, x, sub)


def _nt_reference(w: list[float]) -> list[float]:
    """Nᵀ w as the recurrence out_{k+1} = out_k − (w_k + w_{k+1}) through memory, then minus the
    mean of out_0 + out_1 + … (in that order): IEEE doubles, as the kernel's operations."""
    n = len(w)
    out = [0.0] * n
    for k in range(n - 1):
        out[k + 1] = out[k] - (w[k] + w[k + 1])
    acc = 0.0
    for k in range(n):
        acc += out[k]
    mean = acc / n
    return [o - mean for o in out]


@numba.njit
def _nt_in_one_scratch(work: np.ndarray, n: int) -> None:
    chain.nt_apply(work[0:n], work[n : 2 * n])  # as the rhs calls it: two slices of one array


def test_nt_apply_in_registers_is_the_recurrence(rng) -> None:
    for n in (2, 3, 10, 57):
        for scale in (1.0, 1e-300, 1e300):
            w = rng.normal(size=n) * scale
            work = np.concatenate([w, np.empty(n)])
            _nt_in_one_scratch(work, n)
            assert work[n:].tobytes() == np.array(_nt_reference([float(v) for v in w])).tobytes(), (n, scale)
    for bad in (np.nan, np.inf, -np.inf):
        w = rng.normal(size=10)
        w[4] = bad
        work = np.concatenate([w, np.empty(10)])
        _nt_in_one_scratch(work, 10)
        assert work[10:].tobytes() == np.array(_nt_reference([float(v) for v in w])).tobytes(), bad
