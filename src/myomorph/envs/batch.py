"""Evaluate a whole population of open-loop control sequences at once.

Three simulators share one interface, ``simulate(controls, initial=None) -> Trajectories`` with
controls of shape (population, control steps, action size) in the env's action units, starting
from the env's reset state or from ``initial``, a state of ``MorphologyEnv.get_sim_state()``
(model predictive control predicts from the plant's current state):

* :class:`NativeBatch`: ``mujoco.rollout`` over threads, for morphologies that MuJoCo simulates
  natively (``ctrl = action``); bit-identical to stepping the env.
* :class:`EnvLoop`: the plain sequential loop through ``env.step``: the reference the others are
  tested against, and the way to simulate Python-stepped morphologies.
* :class:`ProcessPoolBatch`: chunks of the population in a process pool over the cores.
  Each worker uses the morphology's batch kernel where it has one (the Hill muscle's, driven by
  :class:`~myomorph.envs.hill_batch.HillBatch`).
* :class:`~myomorph.envs.hill_batch.ThreadedHillBatch`: chunks on threads of this process,
  for the Hill muscle's compiled batch loop (which releases the GIL).

:func:`make_simulator` picks the fastest exact one for an env.

A simulation that diverges is flagged in ``Trajectories.diverged`` (its states after divergence
are not meaningful); optimisers give it a finite penalty.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from myomorph.envs.base import MorphologyEnv
from myomorph.envs.mujoco_lib import timers_off
from myomorph.envs.registry import make_env
from myomorph.health import StateBounds
from myomorph.trajectories import Trajectories

__all__ = ["EnvLoop", "NativeBatch", "ProcessPoolBatch", "Trajectories", "make_simulator"]


def _unwrap(env) -> MorphologyEnv:
    env = getattr(env, "unwrapped", env)
    if not isinstance(env, MorphologyEnv):
        raise TypeError(f"expected a myomorph env, got {type(env).__name__}")
    return env


def _check_controls(env: MorphologyEnv, controls: np.ndarray) -> np.ndarray:
    controls = np.asarray(controls, dtype=np.float64)
    nu = env.action_space.shape[0]
    if controls.ndim != 3 or controls.shape[2] != nu:
        raise ValueError(f"controls must have shape (population, steps, {nu}), got {controls.shape}")
    if not np.isfinite(controls).all():
        raise ValueError("controls contain NaN or inf")
    return np.clip(controls, env.action_space.low, env.action_space.high)


def _diverged(bounds: StateBounds, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """(P,): True where any state of a trajectory fails the env's physical health check."""
    return bounds.bad(qpos, qvel).any(axis=-1)


class NativeBatch:
    """``mujoco.rollout`` of a population from the env's reset state, over threads.

    Args:
        env: a myomorph env whose morphology is native (``python_step`` false).
        seed: the reset seed that fixes the initial state.
        nthread: worker threads (default: the machine's cores).
    """

    def __init__(self, env, seed: int = 0, nthread: int | None = None) -> None:
        self.env = _unwrap(env)
        if self.env.morphology.python_step:
            raise ValueError(
                f"morphology {self.env.morphology.name!r} steps in Python; use EnvLoop or ProcessPoolBatch"
            )
        if self.env.timed_forces:
            raise ValueError("the env carries forces that act while stepping (HipForce); use EnvLoop")
        self._bounds = StateBounds(self.env.model)
        self.env.reset(seed=seed)
        model = self.env.model
        self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.initial_state = np.empty(mujoco.mj_stateSize(model, self._spec))
        mujoco.mj_getState(model, self.env.data, self.initial_state, self._spec)
        # the env's data holds the task's settings (e.g. mocap goals); copies carry them along
        self._datas = [mujoco.MjData(model) for _ in range(nthread or os.cpu_count() or 1)]
        for d in self._datas:
            mujoco.mj_copyData(d, model, self.env.data)
        self._pool = mj_rollout.Rollout(nthread=len(self._datas)) if len(self._datas) > 1 else None
        sizes = [
            mujoco.mj_stateSize(model, int(bit))
            for bit in (mujoco.mjtState.mjSTATE_TIME, mujoco.mjtState.mjSTATE_QPOS, mujoco.mjtState.mjSTATE_QVEL)
        ]
        self._qpos = slice(sizes[0], sizes[0] + sizes[1])
        self._qvel = slice(self._qpos.stop, self._qpos.stop + sizes[2])

    def _full_physics(self, initial: dict[str, np.ndarray] | None) -> np.ndarray:
        if initial is None:
            return self.initial_state
        scratch = self._datas[0]
        mujoco.mj_setState(self.env.model, scratch, initial["sim"], mujoco.mjtState.mjSTATE_INTEGRATION)
        state = np.empty_like(self.initial_state)
        mujoco.mj_getState(self.env.model, scratch, state, self._spec)
        return state

    def simulate(self, controls: np.ndarray, initial: dict[str, np.ndarray] | None = None) -> Trajectories:
        env, model = self.env, self.env.model
        controls = env.morphology.expand(_check_controls(env, controls))  # full ctrl per actuator
        pop, steps, _ = controls.shape
        fs = env.frame_skip
        # hold each control for frame_skip steps; mujoco.rollout's sensordata of step i belongs to
        # the state before it, so one extra step gives the sensors of the last state
        physics_ctrl = np.repeat(controls, fs, axis=1)
        physics_ctrl = np.concatenate([physics_ctrl, physics_ctrl[:, -1:]], axis=1)
        start = self._full_physics(initial)
        init = np.broadcast_to(start, (pop, start.size))
        with timers_off():  # MuJoCo's profiling timers: no physics reads them (mujoco_lib)
            if self._pool is not None:
                state, sensors = self._pool.rollout(model, self._datas, init, physics_ctrl)
            else:
                state, sensors = mj_rollout.rollout(model, self._datas[0], init, physics_ctrl)
        state = state[:, fs - 1 : steps * fs : fs]  # the state after each control step
        sensordata = sensors[:, 0 : steps * fs + 1 : fs]  # the sensors of the initial and those states
        qpos0 = np.broadcast_to(start[self._qpos], (pop, 1, model.nq))
        qvel0 = np.broadcast_to(start[self._qvel], (pop, 1, model.nv))
        qpos = np.concatenate([qpos0, state[:, :, self._qpos]], axis=1)
        qvel = np.concatenate([qvel0, state[:, :, self._qvel]], axis=1)
        return Trajectories(qpos, qvel, sensordata, _diverged(self._bounds, qpos, qvel), env.dt)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None


class EnvLoop:
    """The plain sequential loop: reset the env with the seed, then ``env.step`` each control.

    Works for every morphology; a diverged episode keeps its last healthy state from then on.
    """

    def __init__(self, env, seed: int = 0) -> None:
        self.env = _unwrap(env)
        self.seed = seed
        self._bounds = StateBounds(self.env.model)

    def simulate(self, controls: np.ndarray, initial: dict[str, np.ndarray] | None = None) -> Trajectories:
        env, model = self.env, self.env.model
        controls = _check_controls(env, controls)
        pop, steps, _ = controls.shape
        qpos = np.empty((pop, steps + 1, model.nq))
        qvel = np.empty((pop, steps + 1, model.nv))
        sensordata = np.empty((pop, steps + 1, model.nsensordata))
        diverged = np.zeros(pop, dtype=bool)
        for p in range(pop):
            if initial is None:
                env.reset(seed=self.seed)
            else:
                env.set_sim_state(initial)
            qpos[p, 0], qvel[p, 0], sensordata[p, 0] = env.data.qpos, env.data.qvel, env.data.sensordata
            for k in range(steps):
                if not diverged[p]:
                    info = env.step(controls[p, k])[4]
                    diverged[p] = info["diverged"]
                qpos[p, k + 1], qvel[p, k + 1] = env.data.qpos, env.data.qvel
                sensordata[p, k + 1] = env.data.sensordata
        return Trajectories(qpos, qvel, sensordata, diverged | _diverged(self._bounds, qpos, qvel), env.dt)


_WORKER_SIMULATORS: dict[str, Any] = {}


def _in_process(env: MorphologyEnv, seed: int, compiled: bool = True):
    """The simulator of a Python-stepped env in this process: the morphology's batch kernel
    driven by :class:`~myomorph.envs.hill_batch.HillBatch` where it has one (``compiled``: its
    compiled loop where that applies), else the env loop."""
    if env.morphology.has_batch_kernel:
        from myomorph.envs.hill_batch import HillBatch  # numba loads only for such morphologies

        return HillBatch(env, seed, compiled=compiled)
    return EnvLoop(env, seed)


def _worker_simulator(env_args: dict[str, Any], seed: int, compiled: bool = True):
    """This worker process's simulator for an env (built once, then reused)."""
    key = repr((sorted(env_args.items()), seed, compiled))
    if key not in _WORKER_SIMULATORS:
        _WORKER_SIMULATORS[key] = _in_process(make_env(**env_args), seed, compiled)
    return _WORKER_SIMULATORS[key]


def _simulate_chunk(env_args: dict[str, Any], seed: int, controls: np.ndarray, initial, compiled=True) -> Trajectories:
    return _worker_simulator(env_args, seed, compiled).simulate(controls, initial)


class ProcessPoolBatch:
    """The population split into one chunk per worker process, each simulated with the
    morphology's batch kernel (the Hill muscle's) or else the plain :class:`EnvLoop`.

    Args:
        env_args: ``make_env`` keyword arguments (``task``, ``morphology``, ...), so workers can
            build their own env.
        seed: the reset seed.
        workers: processes (default: the machine's cores).
        compiled: False makes the workers' Hill batches take their Python loop (the same
            numbers; for benchmarks of the two).
    """

    def __init__(
        self, env_args: dict[str, Any], seed: int = 0, workers: int | None = None, compiled: bool = True
    ) -> None:
        self.env_args, self.seed, self.compiled = dict(env_args), seed, compiled
        self.env = make_env(**self.env_args)
        self.workers = workers or os.cpu_count() or 1
        self._pool = ProcessPoolExecutor(self.workers)

    def simulate(self, controls: np.ndarray, initial: dict[str, np.ndarray] | None = None) -> Trajectories:
        controls = _check_controls(self.env, controls)
        chunks = [c for c in np.array_split(controls, self.workers) if len(c)]
        n = len(chunks)
        parts = list(
            self._pool.map(
                _simulate_chunk, [self.env_args] * n, [self.seed] * n, chunks, [initial] * n, [self.compiled] * n
            )
        )
        return Trajectories.concatenate(parts)

    def close(self) -> None:
        self._pool.shutdown()


def make_simulator(env_args: dict[str, Any], seed: int = 0, workers: int | None = None):
    """The fastest exact simulator for an env: ``mujoco.rollout`` over threads for native
    morphologies; for the Hill muscle along tendons, its compiled batch loop over ``workers``
    threads (:class:`~myomorph.envs.hill_batch.ThreadedHillBatch`: the loop releases the GIL);
    otherwise the morphology's batch kernel or the env loop, in a process pool over ``workers``
    processes when there are several (processes beat threads there: the Python between MuJoCo
    calls holds the GIL)."""
    env = make_env(**env_args)
    n = workers or os.cpu_count() or 1
    if env.timed_forces:  # forces applied while stepping: only the env's own step has them
        return EnvLoop(env, seed)
    if not env.morphology.python_step:
        return NativeBatch(env, seed, nthread=n)
    if n > 1:
        if env.morphology.has_batch_kernel:
            from myomorph.envs.hill_batch import HillBatch, ThreadedHillBatch

            if HillBatch(env, seed).compiled:
                return ThreadedHillBatch([env] + [make_env(**env_args) for _ in range(n - 1)], seed)
        return ProcessPoolBatch(env_args, seed, n)
    return _in_process(env, seed)
