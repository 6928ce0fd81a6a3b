"""Many open-loop control sequences of one Python-stepped env at once, for optimal control.

:class:`HillBatch` drives a morphology's batch kernel (``Morphology.batch_kernel``, see
:class:`~myomorph.morphologies.base.BatchKernel`; today the Hill muscle's
:class:`~myomorph.morphologies.hill_kernels.HillBatchKernel`) with the interface of the
simulators in :mod:`myomorph.envs.batch`: ``simulate(controls, initial=None) -> Trajectories``
with controls of shape (population, control steps, n_actions) and the trajectories at the
control step, the initial state included. It keeps one ``MjData`` per simulation (copies of the
env's data at the initial state) and advances all of them physics step by physics step: the
Python loop runs over time steps (and, for MuJoCo's calls, over the simulations), the
morphology's maths of the whole batch is one compiled call per physics step.

The calls per simulation reproduce the env's (``MorphologyEnv.step``) exactly, so the results
equal stepping the env once per sequence bit for bit (``tests/test_hill_coupling_batch.py``):

* per physics step: MuJoCo's position and velocity stages for the current state, the muscle
  kernel (``ctrl``), then the physics step. With MuJoCo's RK4 that is ``mj_fwdPosition``,
  ``mj_fwdVelocity``, then ``mj_step``'s own sequence (``mj_checkPos``, ``mj_checkVel``,
  ``mj_forward``, ``mj_checkAcc``, ``mj_RungeKutta``) with ``mj_forward`` replaced by
  ``mj_forwardSkip`` from the acceleration stage on, without sensors: the env's numbers
  (``mj_fwdPosition``, ``mj_fwdVelocity``, ``mj_step``) without computing the position and
  velocity stages twice (the sensors are computed by the closing ``mj_forward`` below, the
  only place they are read); with Euler or implicit integrators ``mj_step1`` and
  ``mj_step2``, which compute the same numbers without redoing the position stage;
* per control step: the env's closing ``mj_forward`` (forces for the new state, sensors and
  the solver's warm start), and its divergence check after every physics step: a simulation
  that raises a MuJoCo divergence warning stops there and is flagged in ``diverged``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from myomorph.envs.base import MorphologyEnv
from myomorph.envs.batch import Trajectories
from myomorph.health import WATCHED_WARNINGS as _WARNING_IDS
from myomorph.health import StateBounds
from myomorph.morphologies import hill_kernels as hk

_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
# integrators that mj_step1 / mj_step2 reproduce (MuJoCo's RK4 is not split)
_SPLIT = tuple(getattr(mujoco.mjtIntegrator, f"mjINT_{k}") for k in ("EULER", "IMPLICIT", "IMPLICITFAST"))


class HillBatch:
    """Batched simulation of an env whose morphology has a batch kernel (the Hill muscle).

    Args:
        env: a :class:`~myomorph.envs.MorphologyEnv` (or a wrapper of one) whose morphology
            has ``has_batch_kernel`` (a :class:`~myomorph.morphologies.hill.HillMuscle`).
        seed: the reset seed that fixes the initial state (when ``simulate`` gets none).

    After ``simulate``, ``muscle_force`` (P, T + 1, n) and ``muscle_activation`` hold the
    kernel's ``force`` and ``activation`` outputs (F_MTU and a) at each recorded state, and the
    env is left at the initial state.
    """

    def __init__(self, env, seed: int = 0) -> None:
        env = getattr(env, "unwrapped", env)
        if not isinstance(env, MorphologyEnv) or not env.morphology.has_batch_kernel:
            raise TypeError(f"HillBatch needs a myomorph env whose morphology has a batch kernel (hill), got {env!r}")
        if env.timed_forces:
            raise ValueError("HillBatch: the env carries forces that act while stepping (HipForce); use EnvLoop")
        self.env, self.seed = env, seed
        self._bounds = StateBounds(env.model)
        self._datas: list[mujoco.MjData] = []
        self.muscle_force = np.zeros((0, 0, 0))
        self.muscle_activation = np.zeros((0, 0, 0))

    def _check_controls(self, controls) -> np.ndarray:
        controls = np.asarray(controls, dtype=np.float64)
        n = self.env.action_space.shape[0]
        if controls.ndim != 3 or controls.shape[2] != n:
            raise ValueError(f"controls must have shape (population, steps, {n}), got {controls.shape}")
        if not np.isfinite(controls).all():
            raise ValueError("controls contain NaN or inf")
        return self.env.morphology.expand(np.clip(controls, self.env.action_space.low, self.env.action_space.high))

    def simulate(self, controls, initial: dict[str, np.ndarray] | None = None) -> Trajectories:
        """Simulate each sequence from the env's reset state (or from ``initial``, a state of
        ``MorphologyEnv.get_sim_state()``).

        Args:
            controls: (P, T, n_actions) controls, held for one control step each.
            initial: optional start state.

        Returns:
            :class:`~myomorph.envs.batch.Trajectories` with qpos, qvel, sensordata of shape
            (P, T + 1, .) and ``diverged`` (P,).
        """
        env, model = self.env, self.env.model
        controls = self._check_controls(controls)
        pop, steps, n = controls.shape
        if initial is None:
            env.reset(seed=self.seed)
        else:
            env.set_sim_state(initial)
        while len(self._datas) < pop:
            self._datas.append(mujoco.MjData(model))
        datas = self._datas[:pop]
        for d in datas:
            mujoco.mj_copyData(d, model, env.data)
        kernel = env.morphology.batch_kernel(datas)

        warnings = hk.typed_views([d.warning.number for d in datas])
        totals = np.array([int(d.warning.number[_WARNING_IDS].sum()) for d in datas], dtype=np.int64)
        alive = np.ones(pop, dtype=np.bool_)
        live = list(datas)
        split = model.opt.integrator in _SPLIT
        fwdinv = bool(model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_FWDINV)
        energy = bool(model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY)

        qpos = np.empty((pop, steps + 1, model.nq))
        qvel = np.empty((pop, steps + 1, model.nv))
        sensordata = np.empty((pop, steps + 1, model.nsensordata))
        force = np.empty((pop, steps + 1, n))
        activation = np.empty((pop, steps + 1, n))
        qpos[:, 0], qvel[:, 0], sensordata[:, 0] = env.data.qpos, env.data.qvel, env.data.sensordata
        out = kernel.outputs()
        force[:, 0], activation[:, 0] = out["force"], out["activation"]
        frame_skip = env.frame_skip
        for t in range(steps):
            kernel.set_controls(controls[:, t])
            for _ in range(frame_skip):
                if not live:
                    break
                if split:
                    for d in live:
                        mujoco.mj_step1(model, d)
                    kernel.forces()
                    for d in live:
                        mujoco.mj_step2(model, d)
                else:
                    for d in live:
                        mujoco.mj_fwdPosition(model, d)
                        mujoco.mj_fwdVelocity(model, d)
                    kernel.forces()
                    for d in live:  # mj_step without redoing the position and velocity stages
                        mujoco.mj_checkPos(model, d)
                        mujoco.mj_checkVel(model, d)
                        mujoco.mj_forwardSkip(model, d, _VEL, 1)
                        mujoco.mj_checkAcc(model, d)
                        if fwdinv:
                            mujoco.mj_compareFwdInv(model, d)
                        mujoco.mj_RungeKutta(model, d, 4)
                kernel.advance()
                if hk.new_warnings(warnings, _WARNING_IDS, totals, alive):
                    live = [d for d, ok in zip(datas, alive) if ok]
            # the env's closing forward: forces of the new state, sensors, solver warm start
            for d in live:
                mujoco.mj_fwdPosition(model, d)
                mujoco.mj_fwdVelocity(model, d)
            if live:
                kernel.forces()
            for d in live:  # mj_forward without redoing the position and velocity stages
                mujoco.mj_sensorPos(model, d)
                mujoco.mj_sensorVel(model, d)
                if energy:
                    mujoco.mj_energyPos(model, d)
                    mujoco.mj_energyVel(model, d)
                mujoco.mj_forwardSkip(model, d, _VEL, 0)
            if live and hk.new_warnings(warnings, _WARNING_IDS, totals, alive):
                live = [d for d, ok in zip(datas, alive) if ok]
            for p, d in enumerate(datas):
                qpos[p, t + 1], qvel[p, t + 1], sensordata[p, t + 1] = d.qpos, d.qvel, d.sensordata
            out = kernel.outputs()
            force[:, t + 1], activation[:, t + 1] = out["force"], out["activation"]
            unhealthy = alive & self._bounds.bad(qpos[:, t + 1], qvel[:, t + 1])
            if unhealthy.any():  # the env's physical check: such a rollout stops here, as the env does
                alive &= ~unhealthy
                live = [d for d, ok in zip(datas, alive) if ok]
        self.muscle_force, self.muscle_activation = force, activation
        bad = ~(np.isfinite(qpos).all(axis=(1, 2)) & np.isfinite(qvel).all(axis=(1, 2)))
        return Trajectories(qpos, qvel, sensordata, ~alive | bad, env.dt)

    def close(self) -> None:
        """Nothing to release (kept for the simulator interface)."""


__all__ = ["HillBatch"]
