"""A learned policy as a controller: the network exported by ``snake-mj train`` (a policy file,
:mod:`snake_mj.policy`) run in the same control loop as the book's laws, with numpy alone.

Each control period the controller builds the observation the policy was trained on from the
measurement (:mod:`snake_mj.observation`: what a controller sees, with the task's noise), and
every ``control_periods`` periods (the environment's step, 10 ms by default) it evaluates the
network and holds the torque until the next evaluation, as the environment held the action in
training (the loop's compiled blocks run the periods that hold it: :meth:`PolicyController.compiled_law`).
``controller.path`` names the file; a missing or corrupt file, or one trained for
another link count, is an error naming the key.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import ControlContext, Controller, require
from snake_mj import observation
from snake_mj.policy import load
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement, Signal


@dataclass(frozen=True)
class PolicyParams:
    """Scenario keys of the ``policy`` controller.

    Attributes:
        path: the policy file (``.npz`` written by ``snake-mj train``; relative paths from the
            working directory).
    """

    path: str = ""


class PolicyController(Controller):
    """A trained policy's deterministic action, held for its control periods (module docstring)."""

    kind = "policy"
    Params = PolicyParams
    robot_kinds = ("planar", "channel")
    signals = (Signal("action_norm", "-", "‖a‖ (the policy's action in [−1, 1])"),)

    def __init__(self, ctx: ControlContext, params: PolicyParams | None = None) -> None:
        p = params or PolicyParams()
        require("path", bool(p.path), p.path, "name a policy file (snake-mj train writes policy.npz)")
        self.policy = load(p.path)
        n = ctx.robot.n
        want = sum(observation.sizes(n).values())
        if self.policy.obs_size != want or self.policy.action_size != n - 1:
            raise ValueError(f"controller.path = {p.path!r}: the policy takes {self.policy.obs_size} observations "
                             f"and gives {self.policy.action_size} torques; this robot (n = {n}) has {want} and "
                             f"{n - 1}")
        if tuple(self.policy.obs_keys) != observation.KEYS:
            raise ValueError(f"controller.path = {p.path!r}: observation keys {self.policy.obs_keys} differ from "
                             f"{observation.KEYS}")
        self.hold = self.policy.control_periods
        super().__init__(ctx, p)

    def reset(self) -> None:
        self._k = 0
        self._tau = np.zeros(self.ctx.robot.n - 1)
        self._norm = 0.0

    def compiled_law(self) -> CompiledLaw | None:
        """The periods that hold the torque, for the loop's compiled blocks (family ``"held"``: the
        held torque and the period count; a period that evaluates the network stops the block and
        runs here). The policy controller itself only, None for a subclass or a patched step."""
        if type(self) is not PolicyController or "step" in vars(self):
            return None
        state, held = np.zeros(2, dtype=np.int64), np.zeros(self.ctx.robot.n - 1)

        def load() -> None:
            state[0], state[1] = self._k, self.hold
            held[:] = self._tau

        def store() -> None:
            self._k = int(state[0])

        return CompiledLaw("held", (state, held), load, store)

    def step(self, meas: Measurement) -> ControlOutput:
        if self._k % self.hold == 0:
            a = self.policy.act(observation.flat(observation.observe(meas)))
            self._tau = self.policy.action_bound * a
            self._norm = float(np.linalg.norm(a))
        self._k += 1
        return ControlOutput(self._tau.copy(), {"action_norm": self._norm})


__all__ = ["PolicyController", "PolicyParams"]
