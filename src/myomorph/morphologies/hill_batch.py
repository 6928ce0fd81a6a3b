"""Many open-loop stimulation sequences of one Hill-muscle env at once, for optimal control.

:class:`HillBatch` has the interface of the simulators in :mod:`myomorph.optim.rollout`:
``simulate(controls, initial=None) -> Trajectories`` with controls of shape
(population, control steps, n_muscles) and the trajectories at the control step, the initial
state included. It keeps one ``MjData`` per simulation (copies of the env's data at the
initial state) and advances all of them physics step by physics step: the Python loop runs
over time steps (and, for MuJoCo's calls, over the simulations), the muscle maths of the whole
(population, n_muscles) batch is one compiled call per physics step
(:mod:`~myomorph.morphologies.hill_kernels`, the same kernel the env's morphology runs).

The calls per simulation reproduce the env's (``MorphologyEnv.step`` with a
:class:`~myomorph.morphologies.hill.HillMuscle`) exactly, so the results equal stepping the
env once per sequence bit for bit (``tests/test_hill_coupling.py``):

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

from myomorph.envs import MorphologyEnv
from myomorph.health import WATCHED_WARNINGS as _WARNING_IDS
from myomorph.morphologies import hill_kernels as hk
from myomorph.morphologies.hill import HillMuscle
from myomorph.optim.rollout import Trajectories

_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
# integrators that mj_step1 / mj_step2 reproduce (MuJoCo's RK4 is not split)
_SPLIT = tuple(getattr(mujoco.mjtIntegrator, f"mjINT_{k}") for k in ("EULER", "IMPLICIT", "IMPLICITFAST"))


class HillBatch:
    """Batched simulation of a Hill-muscle env for populations of stimulation sequences.

    Args:
        env: a :class:`~myomorph.envs.MorphologyEnv` (or a wrapper of one) whose morphology is
            a :class:`~myomorph.morphologies.hill.HillMuscle`.
        seed: the reset seed that fixes the initial state (when ``simulate`` gets none).

    After ``simulate``, ``muscle_force`` (P, T + 1, n) and ``muscle_activation`` hold F_MTU and
    a at each recorded state, and the env is left at the initial state.
    """

    def __init__(self, env, seed: int = 0) -> None:
        env = getattr(env, "unwrapped", env)
        if not isinstance(env, MorphologyEnv) or not isinstance(env.morphology, HillMuscle):
            raise TypeError(f"HillBatch needs a myomorph env with the hill morphology, got {env!r}")
        self.env, self.seed = env, seed
        self.morph: HillMuscle = env.morphology
        self._datas: list[mujoco.MjData] = []
        self.muscle_force = np.zeros((0, 0, 0))
        self.muscle_activation = np.zeros((0, 0, 0))

    def _check_controls(self, controls) -> np.ndarray:
        controls = np.asarray(controls, dtype=np.float64)
        n = len(self.morph.muscle_names)
        if controls.ndim != 3 or controls.shape[2] != n:
            raise ValueError(f"controls must have shape (population, steps, {n}), got {controls.shape}")
        if not np.isfinite(controls).all():
            raise ValueError("controls contain NaN or inf")
        return np.clip(controls, 0.0, 1.0)

    def simulate(self, controls, initial: dict[str, np.ndarray] | None = None) -> Trajectories:
        """Simulate each sequence from the env's reset state (or from ``initial``, a state of
        ``MorphologyEnv.get_sim_state()``).

        Args:
            controls: (P, T, n_muscles) stimulations, held for one control step each.
            initial: optional start state.

        Returns:
            :class:`~myomorph.optim.rollout.Trajectories` with qpos, qvel, sensordata of shape
            (P, T + 1, .) and ``diverged`` (P,).
        """
        env, morph, model = self.env, self.morph, self.env.model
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

        # batch buffers, initialised from the morphology's state (see HillMuscle.bind)
        c0 = morph._cur
        S = np.empty((2, 2, pop, n))
        S[0] = morph._S[c0, :, 0][:, None, :]
        W = np.empty((7, pop, n))
        W[:] = morph._W[:, 0][:, None, :]
        cur = 0
        ctrls = hk.typed_views([d.ctrl for d in datas])
        lever = morph.constant_lever_arms
        if lever:
            Qs, QVs = hk.typed_views([d.qpos for d in datas]), hk.typed_views([d.qvel for d in datas])
            R0 = np.ascontiguousarray(np.broadcast_to(morph._R0, (pop, *morph._R0.shape[1:])))
            l0 = np.ascontiguousarray(np.broadcast_to(morph._l0, (pop, n)))
            q0 = np.ascontiguousarray(np.broadcast_to(morph._q0, (pop, morph._q0.shape[1])))
        else:
            Ls, DLs = hk.typed_views([d.ten_length for d in datas]), hk.typed_views([d.ten_velocity for d in datas])
        average = morph.coupling == "average"
        cfg = (morph._dt, morph.n_substeps, morph._method, morph.flags, average, morph._P, morph._act)

        def kernel(c: int) -> None:
            if lever:
                hk.lever_step(Qs, QVs, ctrls, morph._qadr, morph._dadr, morph._aid, R0, l0, q0, S, W, c, *cfg)
            else:
                hk.tendon_step(Ls, DLs, ctrls, morph._tid, morph._aid, S, W, c, *cfg)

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
        force[:, 0], activation[:, 0] = W[3], W[5]
        frame_skip = env.frame_skip
        for t in range(steps):
            W[0] = controls[:, t]
            for _ in range(frame_skip):
                if not live:
                    break
                if split:
                    for d in live:
                        mujoco.mj_step1(model, d)
                    kernel(cur)
                    for d in live:
                        mujoco.mj_step2(model, d)
                else:
                    for d in live:
                        mujoco.mj_fwdPosition(model, d)
                        mujoco.mj_fwdVelocity(model, d)
                    kernel(cur)
                    for d in live:  # mj_step without redoing the position and velocity stages
                        mujoco.mj_checkPos(model, d)
                        mujoco.mj_checkVel(model, d)
                        mujoco.mj_forwardSkip(model, d, _VEL, 1)
                        mujoco.mj_checkAcc(model, d)
                        if fwdinv:
                            mujoco.mj_compareFwdInv(model, d)
                        mujoco.mj_RungeKutta(model, d, 4)
                cur = 1 - cur
                if hk.new_warnings(warnings, _WARNING_IDS, totals, alive):
                    live = [d for d, ok in zip(datas, alive) if ok]
            # the env's closing forward: forces of the new state, sensors, solver warm start
            for d in live:
                mujoco.mj_fwdPosition(model, d)
                mujoco.mj_fwdVelocity(model, d)
            if live:
                kernel(cur)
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
            force[:, t + 1], activation[:, t + 1] = W[3], W[5]
        self.muscle_force, self.muscle_activation = force, activation
        bad = ~(np.isfinite(qpos).all(axis=(1, 2)) & np.isfinite(qvel).all(axis=(1, 2)))
        return Trajectories(qpos, qvel, sensordata, ~alive | bad, env.dt)

    def close(self) -> None:
        """Nothing to release (kept for the simulator interface)."""


__all__ = ["HillBatch"]
