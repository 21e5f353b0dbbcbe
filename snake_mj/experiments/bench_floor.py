"""The bench's physics floors (:mod:`snake_mj.experiments.bench`): what a run's plant was given,
recorded from an untimed run, replayed on a fresh plant without the control loop (on MuJoCo bare
``mj_step`` calls, on the analytic engine the plant's own compiled step)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np


class Recording:
    """Records what the physics steps of a MuJoCo run were given (for the floor replay): the
    torque of each control step, and before every physics step, once the plant's own hook
    (:meth:`MujocoPlant._before_physics_step`: the channel's wall stiffness, friction and applied
    forces) has run, the pair friction, the pair stiffness and the applied body forces. One
    wrapper and one compiled copy per physics step."""

    def __init__(self, plant: Any, steps: int) -> None:
        from snake_mj.robots.snake.plant._kernels import record_step

        m, d = plant.model, plant.data
        physics = steps * plant.n_sub
        self.n_sub = plant.n_sub
        self.tau = np.zeros((steps, plant.n_inputs))
        self.friction = np.zeros((physics,) + m.pair_friction.shape)
        self.solref = np.zeros((physics,) + m.pair_solref.shape)
        self.xfrc = np.zeros((physics,) + d.xfrc_applied.shape)
        self.k = 0  # control steps recorded
        self.j = 0  # physics steps recorded
        inner_step, inner_hook = plant.step, plant._before_physics_step
        rec = self
        pf, ps, xf = m.pair_friction, m.pair_solref, d.xfrc_applied  # views, looked up once
        F, S, X, T = self.friction, self.solref, self.xfrc, self.tau

        def hook(k: int) -> None:
            inner_hook(k)
            j = rec.j
            if j < physics:
                record_step(j, pf, ps, xf, F, S, X)
                rec.j = j + 1

        def step(tau: np.ndarray) -> np.ndarray:
            out = inner_step(tau)
            if rec.k < steps:
                T[rec.k] = out
                rec.k += 1
            return out

        plant._before_physics_step = hook
        plant.step = step


class AnalyticRecording:
    """Records what an analytic run's plant was given: the torque of each control step and each
    friction the task set (:meth:`set_ground_friction`, with the step it came before)."""

    def __init__(self, plant: Any, steps: int) -> None:
        self.tau = np.zeros((steps, plant.n_inputs))
        self.friction: list[tuple[int, float, float]] = []
        self.k = 0
        inner_step = plant.step
        inner_set = getattr(plant, "set_ground_friction", None)
        rec = self

        def step(tau: np.ndarray) -> np.ndarray:
            out = inner_step(tau)
            if rec.k < steps:
                rec.tau[rec.k] = out
                rec.k += 1
            return out

        plant.step = step
        if inner_set is not None:
            def set_friction(ct: float, cn: float) -> None:
                rec.friction.append((rec.k, ct, cn))
                inner_set(ct, cn)

            plant.set_ground_friction = set_friction


def analytic_floor(sc: Any, rec: AnalyticRecording) -> Callable[[], float]:
    """One timed replay per call: seconds per control step of the analytic plant's own compiled
    step alone, replaying ``rec`` on a fresh plant (its torques, and the frictions where the task
    set them): the analytic counterpart of the MuJoCo floor."""
    from snake_mj import build

    steps = rec.k
    at: dict[int, list[tuple[float, float]]] = {}
    for k, ct, cn in rec.friction:
        at.setdefault(k, []).append((ct, cn))

    def replay() -> float:
        plant = build.make_plant(sc, "analytic")
        plant.reset(build.make_task(sc).initial_state())
        step, tau = plant.step, rec.tau
        setf = getattr(plant, "set_ground_friction", None)
        t0 = time.perf_counter()
        for k in range(steps):
            for ct, cn in at.get(k, ()):
                setf(ct, cn)
            step(tau[k])
        return (time.perf_counter() - t0) / max(steps, 1)

    return replay


def mujoco_floor(sc: Any, engine: str, rec: Recording) -> tuple[Callable[[], float], Callable[[], float]]:
    """Two replays of ``rec`` on a fresh plant each call: the timed one (seconds per control step
    of the physics alone) and an untimed one that gives the constraint solver's mean iteration
    count per physics step (what makes one run's physics costlier than another's on the same model)."""
    import mujoco

    from snake_mj import build

    steps, n_sub = rec.k, rec.n_sub
    physics = steps * n_sub
    F, S, X, tau = rec.friction[:physics], rec.solref[:physics], rec.xfrc[:physics], rec.tau[:steps]
    # write the model and data inputs only in the physics steps where the plant changed them
    new_f = [j == 0 or not np.array_equal(F[j], F[j - 1]) for j in range(physics)]
    new_s = [j == 0 or not np.array_equal(S[j], S[j - 1]) for j in range(physics)]
    new_x = [j == 0 or not np.array_equal(X[j], X[j - 1]) for j in range(physics)]

    def replay(step) -> float:  # seconds per control step, ``step`` called for every mj_step
        plant = build.make_plant(sc, engine)
        plant.reset(build.make_task(sc).initial_state())
        m, d = plant.model, plant.data
        act = plant.act
        pf, ps, xf = m.pair_friction, m.pair_solref, d.xfrc_applied
        t0 = time.perf_counter()
        j = 0
        for k in range(steps):
            d.ctrl[act] = plant._controls(tau[k])
            for _ in range(n_sub):
                if new_f[j]:
                    pf[:] = F[j]
                if new_s[j]:
                    ps[:] = S[j]
                if new_x[j]:
                    xf[:] = X[j]
                step(m, d)
                j += 1
        return (time.perf_counter() - t0) / max(steps, 1)

    def iterations() -> float:
        niter = [0, 0]  # iterations, physics steps

        def counted(m, d) -> None:
            mujoco.mj_step(m, d)
            niter[0] += int(d.solver_niter[0])
            niter[1] += 1

        replay(counted)
        return niter[0] / max(niter[1], 1)

    return (lambda: replay(mujoco.mj_step)), iterations


__all__ = ["AnalyticRecording", "Recording", "analytic_floor", "mujoco_floor"]
