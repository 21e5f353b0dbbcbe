"""Perturbations between the plant and the controller, and of the controller's nominal model.

The uncertainty a real robot meets, each a ``[perturb]`` scenario key, off by default (so every
existing run is unchanged, bit for bit):

| key | unit | what |
|---|---|---|
| ``noise_theta_rad`` | rad | σ of Gaussian noise added to each measured link angle θ_i |
| ``noise_theta_dot_radps`` | rad/s | σ on each measured link rate θ̇_i |
| ``noise_p_m`` | m | σ on each measured CM coordinate |
| ``noise_p_dot_mps`` | m/s | σ on each measured CM velocity component |
| ``delay_steps`` | control periods | the torque computed at t reaches the actuators at t + k Te (zero torque before) |
| ``torque_limit_nm`` | N m | a tighter actuator limit than the robot's (0: the robot's own) |
| ``nominal_mass_scale``, ``_inertia_scale``, ``_length_scale`` | - | nominal m, J, l = true × these |
| ``nominal_friction_scale`` | - | nominal friction (ĉ_t, ĉ_n; μ̂_fric in the channel) = true × this |
| ``initial_heading_sd_rad`` | rad | σ of a Gaussian offset of the initial heading (the whole straight body turns) |
| ``initial_posture_sd_rad`` | rad | σ of independent Gaussian offsets of each initial link angle |

Each random perturbation draws from its own stream of the scenario's ``seed``
(``numpy.random.SeedSequence(seed, spawn_key=(k,))``, k in :data:`STREAMS`: one per noise
channel θ, θ̇, p, ṗ, one for the initial heading, one for the initial posture), independent of
the friction schedule's stream (``default_rng(seed)``) and of each other: enabling one leaves
the draws of every other of the same seed unchanged (``tests/test_perturb.py``).

The controller's ``Measurement.tau_applied`` is the torque the actuators applied in the last
period (after the delay and the saturation): what the plant did, as a torque sensor reports it.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from snake_mj.errors import ScenarioError
from snake_mj.protocol import Measurement

if TYPE_CHECKING:
    from snake_mj.scenario import Scenario

STREAMS = {"noise_theta": 1, "noise_theta_dot": 2, "noise_p": 3, "noise_p_dot": 4, "initial_heading": 5,
           "initial_posture": 6}
"""Spawn keys of the perturbation streams of a seed (the friction schedule uses the seed itself)."""


def stream(seed: int, name: str) -> np.random.Generator:
    """The generator of one perturbation stream of ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(STREAMS[name],)))


SCALE_MAX = 1000.0
"""The nominal model's scales lie in [1/SCALE_MAX, SCALE_MAX]: a model off by more than a factor
1000 describes another robot (and at 1e300 its products m l², J, ... overflow float64)."""


@dataclass(frozen=True)
class PerturbParams:
    """The ``[perturb]`` keys (see the module docstring's table for units)."""

    noise_theta_rad: float = 0.0
    noise_theta_dot_radps: float = 0.0
    noise_p_m: float = 0.0
    noise_p_dot_mps: float = 0.0
    delay_steps: int = 0
    torque_limit_nm: float = 0.0
    nominal_mass_scale: float = 1.0
    nominal_inertia_scale: float = 1.0
    nominal_length_scale: float = 1.0
    nominal_friction_scale: float = 1.0
    initial_heading_sd_rad: float = 0.0
    initial_posture_sd_rad: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            key = f"perturb.{f.name}"
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ScenarioError(key, f"bad value {v!r}: must be a finite number")
            if f.name.endswith("_scale"):
                if not 1 / SCALE_MAX <= v <= SCALE_MAX:
                    raise ScenarioError(key, f"bad value {v!r}: a scale must lie in [{1 / SCALE_MAX:g}, {SCALE_MAX:g}]")
            elif v < 0:
                raise ScenarioError(key, f"bad value {v!r}: must be >= 0")
        if not isinstance(self.delay_steps, int):
            raise ScenarioError("perturb.delay_steps", f"bad value {self.delay_steps!r}: a whole number of periods")

    @property
    def noise(self) -> tuple[float, float, float, float]:
        return (self.noise_theta_rad, self.noise_theta_dot_radps, self.noise_p_m, self.noise_p_dot_mps)

    @property
    def acts_in_loop(self) -> bool:
        """Whether the loop needs a :class:`Perturbation` (measurement noise or a delay)."""
        return any(s > 0 for s in self.noise) or self.delay_steps > 0

    @property
    def active(self) -> dict[str, Any]:
        """The keys that differ from their defaults (recorded with the run)."""
        base = PerturbParams()
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) != getattr(base, f.name)}


class Perturbation:
    """The measurement and actuation stages of one run (the loop calls :meth:`observe` on every
    measurement and :meth:`actuate` on every command)."""

    def __init__(self, params: PerturbParams, seed: int) -> None:
        self.params = params
        self.seed = int(seed)
        self.noisy = any(s > 0 for s in params.noise)
        self.reset()

    def reset(self) -> None:
        self.rngs = [stream(self.seed, k) for k in ("noise_theta", "noise_theta_dot", "noise_p", "noise_p_dot")]
        self.queue: collections.deque = collections.deque()

    def observe(self, meas: Measurement) -> Measurement:
        """The measurement with Gaussian noise on θ, θ̇, p, ṗ (each from its own stream; a channel
        whose σ is 0 is untouched and draws nothing)."""
        if not self.noisy:
            return meas
        fields_ = ("theta", "theta_dot", "p", "p_dot")
        new = {}
        for name, sigma, rng in zip(fields_, self.params.noise, self.rngs, strict=True):
            if sigma > 0:
                x = getattr(meas, name)
                noisy = x + sigma * rng.standard_normal(len(x))
                noisy.setflags(write=False)  # read-only, as the noise-free measurement's views are
                new[name] = noisy
        return meas._replace(**new)

    def block_noise(self, count: int, n: int) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """The noise of ``count`` periods for the loop's compiled blocks (:mod:`snake_mj.blocks`), in
        the flat state's layout (θ, p, θ̇, ṗ): (the standard normal draws, count × state length;
        σ of each state entry, 0 where the channel is noise-free), and the generators' states
        before the draws (for :meth:`rewind`). Each channel's draws for the periods at once are
        its draws one period at a time (numpy's generators fill in order), and a noise-free
        channel draws nothing, as in :meth:`observe`."""
        from snake_mj.state import BookState

        sl = BookState.slices(n)
        order = (sl[0], sl[2], sl[1], sl[3])  # the streams' order: θ, θ̇, p, ṗ
        z = np.zeros((count, sl[3].stop))
        sig = np.zeros(sl[3].stop)
        saved = [rng.bit_generator.state for rng in self.rngs]
        for where, sigma, rng in zip(order, self.params.noise, self.rngs, strict=True):
            if sigma > 0:
                z[:, where] = rng.standard_normal((count, where.stop - where.start))
                sig[where] = sigma
        return z, sig, saved

    def rewind(self, saved: list[dict[str, Any]], used: int, n: int) -> None:
        """Put the generators where ``used`` periods of :meth:`block_noise` leave them (a block that
        stopped early: the Python loop draws the next period's noise itself)."""
        for rng, state in zip(self.rngs, saved, strict=True):
            rng.bit_generator.state = state
        if used:
            self.block_noise(used, n)

    def block_queue(self, nj: int) -> tuple[np.ndarray, int]:
        """The commands waiting in the delay (oldest first) as a (delay + 1) × nj ring for the
        compiled blocks, and how many there are."""
        ring = np.zeros((self.params.delay_steps + 1, nj))
        for i, tau in enumerate(self.queue):
            ring[i] = tau
        return ring, len(self.queue)

    def store_queue(self, ring: np.ndarray, head: int, size: int) -> None:
        """The delay's commands back from a block's ring (``size`` of them from ``head``)."""
        m = ring.shape[0]
        self.queue = collections.deque(ring[(head + i) % m].copy() for i in range(size))

    def actuate(self, tau: np.ndarray) -> np.ndarray:
        """The torque that reaches the actuators this period: the command of ``delay_steps`` periods
        ago (zeros until then)."""
        k = self.params.delay_steps
        if k == 0:
            return tau
        self.queue.append(np.array(tau, dtype=float))
        if len(self.queue) > k:
            return self.queue.popleft()
        return np.zeros_like(tau, dtype=float)


def initial_offsets(params: PerturbParams, seed: int, n: int) -> np.ndarray:
    """The seeded offsets of the n initial link angles: one heading offset for all (its stream) plus
    one independent offset per link (the posture stream); zeros when both σ are 0."""
    out = np.zeros(n)
    if params.initial_heading_sd_rad > 0:
        out += params.initial_heading_sd_rad * stream(seed, "initial_heading").standard_normal()
    if params.initial_posture_sd_rad > 0:
        out += params.initial_posture_sd_rad * stream(seed, "initial_posture").standard_normal(n)
    return out


def perturb_params(sc: Scenario) -> PerturbParams:
    """The ``[perturb]`` table of a scenario: all off by default, and for the side examples, which
    have no such table."""
    return PerturbParams(**sc.data.get("perturb", {}))


__all__ = ["STREAMS", "PerturbParams", "Perturbation", "initial_offsets", "perturb_params", "stream"]
