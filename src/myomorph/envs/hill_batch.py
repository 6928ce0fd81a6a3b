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

Where it can (the Hill muscle along tendons, MuJoCo's library found), the physics steps of a
control step and the closing forward run in one compiled call (:func:`_control_step`) that
calls MuJoCo's C functions directly (``ctypes`` handles of the library the bindings loaded,
passed to numba) and the muscle kernel in between: the same calls in the same order, so the
same numbers, without a Python call per MuJoCo function and simulation; it releases the GIL,
so :class:`ThreadedHillBatch` runs chunks of a population on threads of one process. Without
it (constant lever arms, or no library handle) the Python loop below runs the same sequence.
One difference: a MuJoCo *error* (not a warning: divergence is a warning and is handled alike)
inside the compiled loop meets MuJoCo's own handler, which prints it and ends the process
(exit status 1), where the Python loop raises ``mujoco.FatalError``; ``HillBatch(...,
compiled=False)`` keeps the exception.
"""

from __future__ import annotations

import ctypes
import itertools
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numba
import numpy as np

from myomorph.envs.base import MorphologyEnv
from myomorph.envs.mujoco_lib import mujoco_library, timers_off
from myomorph.health import WATCHED_WARNINGS as _WARNING_IDS
from myomorph.health import MAX_VELOCITY, StateBounds
from myomorph.morphologies import hill_kernels as hk
from myomorph.trajectories import Trajectories

_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
# integrators that mj_step1 / mj_step2 reproduce (MuJoCo's RK4 is not split)
_SPLIT = tuple(getattr(mujoco.mjtIntegrator, f"mjINT_{k}") for k in ("EULER", "IMPLICIT", "IMPLICITFAST"))

# MuJoCo's C functions the compiled loop calls, in this order (model and data pointers first)
_C_FUNCTIONS = (
    ("mj_fwdPosition", ()),
    ("mj_fwdVelocity", ()),
    ("mj_checkPos", ()),
    ("mj_checkVel", ()),
    ("mj_forwardSkip", (ctypes.c_int, ctypes.c_int)),
    ("mj_checkAcc", ()),
    ("mj_compareFwdInv", ()),
    ("mj_RungeKutta", (ctypes.c_int,)),
    ("mj_step1", ()),
    ("mj_step2", ()),
    ("mj_sensorPos", ()),
    ("mj_sensorVel", ()),
    ("mj_energyPos", ()),
    ("mj_energyVel", ()),
)
_c_functions_cache: list = []


def mujoco_c_functions() -> tuple | None:
    """``ctypes`` handles of the MuJoCo functions in ``_C_FUNCTIONS``, from the very library the
    ``mujoco`` bindings loaded (:func:`~myomorph.envs.mujoco_lib.mujoco_library`: never a second
    copy), or None when it cannot be found."""
    if not _c_functions_cache:
        handles = None
        lib = mujoco_library()
        if lib is not None:
            pointers = [ctypes.c_size_t, ctypes.c_size_t]  # const mjModel*, mjData*
            handles = []
            for name, extra in _C_FUNCTIONS:
                fn = getattr(lib, name)
                fn.argtypes, fn.restype = pointers + list(extra), None
                handles.append(fn)
            handles = tuple(handles)
        _c_functions_cache.append(handles)
    return _c_functions_cache[0]


@numba.njit(cache=True, nogil=True)
def _control_step(fns, m, ptrs, alive, frame_skip, split, fwdinv, energy, warnings, wids, totals, kernel, cur):
    """One control step of every live simulation: ``frame_skip`` physics steps (the sequence of
    the module docstring, the muscle kernel between MuJoCo's stages) and the closing forward.
    ``fns``: :func:`mujoco_c_functions`; ``m``, ``ptrs``: the model's and the datas' addresses;
    ``kernel``: the arguments of ``hill_kernels.tendon_step`` after ``S, W``. Returns the
    kernel's current buffer index."""
    fwd_pos, fwd_vel, check_pos, check_vel, forward_skip, check_acc, compare = fns[:7]
    runge_kutta, step1, step2, sensor_pos, sensor_vel, energy_pos, energy_vel = fns[7:]
    Ls, DLs, ctrls, tid, aid, S, W, dt, n_sub, method, flags, average, P, act = kernel
    pop = ptrs.shape[0]
    for k in range(frame_skip):
        if not alive.any():
            break
        if split:
            for i in range(pop):
                if alive[i]:
                    step1(m, ptrs[i])
        elif k > 0:  # the first physics step starts where a full forward left the data (the
            # closing forward of the last control step, or the env's at the start): its
            # position and velocity stages hold for this state, only controls changed since
            for i in range(pop):
                if alive[i]:
                    fwd_pos(m, ptrs[i])
                    fwd_vel(m, ptrs[i])
        hk.tendon_step(Ls, DLs, ctrls, tid, aid, S, W, cur, dt, n_sub, method, flags, average, P, act)
        for i in range(pop):
            if alive[i]:
                d = ptrs[i]
                if split:
                    step2(m, d)
                else:  # mj_step without redoing the position and velocity stages
                    check_pos(m, d)
                    check_vel(m, d)
                    forward_skip(m, d, _VEL, 1)
                    check_acc(m, d)
                    if fwdinv:
                        compare(m, d)
                    runge_kutta(m, d, 4)
        cur = 1 - cur
        hk.new_warnings(warnings, wids, totals, alive)
    if alive.any():  # the env's closing forward
        for i in range(pop):
            if alive[i]:
                fwd_pos(m, ptrs[i])
                fwd_vel(m, ptrs[i])
        hk.tendon_step(Ls, DLs, ctrls, tid, aid, S, W, cur, dt, n_sub, method, flags, average, P, act)
        for i in range(pop):
            if alive[i]:
                d = ptrs[i]
                sensor_pos(m, d)
                sensor_vel(m, d)
                if energy:
                    energy_pos(m, d)
                    energy_vel(m, d)
                forward_skip(m, d, _VEL, 0)
        hk.new_warnings(warnings, wids, totals, alive)
    return cur


@numba.njit(cache=True, nogil=True)
def _simulate(
    fns,
    m,
    ptrs,
    alive,
    frame_skip,
    split,
    fwdinv,
    energy,
    warnings,
    wids,
    totals,
    kernel,
    cur,
    controls,
    views,
    out,
    bounds,
):
    """Every control step of the batch in one compiled call (no Python, no GIL): hold the
    controls, :func:`_control_step`, record the state (``views``: typed lists of each data's
    qpos, qvel, sensordata; ``out``: qpos, qvel, sensordata, force, activation arrays), and
    stop the rollouts that leave ``bounds`` (low, high, max |qvel|: ``StateBounds.bad``).
    Returns the kernel's current buffer index."""
    Qs, QVs, SDs = views
    qpos, qvel, sensordata, force, activation = out
    low, high, max_velocity = bounds
    W = kernel[6]
    pop, steps = controls.shape[0], controls.shape[1]
    for t in range(steps):
        W[0] = controls[:, t]
        if alive.any():
            cur = _control_step(
                fns, m, ptrs, alive, frame_skip, split, fwdinv, energy, warnings, wids, totals, kernel, cur
            )
        for p in range(pop):
            qpos[p, t + 1] = Qs[p]
            qvel[p, t + 1] = QVs[p]
            sensordata[p, t + 1] = SDs[p]
        force[:, t + 1] = W[3]
        activation[:, t + 1] = W[5]
        for p in range(pop):  # the env's physical check: such a rollout stops here, as the env does
            if alive[p]:
                for k in range(qpos.shape[2]):
                    if not (qpos[p, t + 1, k] >= low[k] and qpos[p, t + 1, k] <= high[k]):
                        alive[p] = False
                for k in range(qvel.shape[2]):
                    if not abs(qvel[p, t + 1, k]) <= max_velocity:
                        alive[p] = False
    return cur


class HillBatch:
    """Batched simulation of an env whose morphology has a batch kernel (the Hill muscle).

    Args:
        env: a :class:`~myomorph.envs.MorphologyEnv` (or a wrapper of one) whose morphology
            has ``has_batch_kernel`` (a :class:`~myomorph.morphologies.hill.HillMuscle`).
        seed: the reset seed that fixes the initial state (when ``simulate`` gets none).
        compiled: step with the compiled loop where it applies (module docstring); False
            always takes the Python loop (the same numbers: tests compare the two).

    After ``simulate``, ``muscle_force`` (P, T + 1, n) and ``muscle_activation`` hold the
    kernel's ``force`` and ``activation`` outputs (F_MTU and a) at each recorded state, and the
    env is left at the initial state.
    """

    def __init__(self, env, seed: int = 0, compiled: bool = True) -> None:
        env = getattr(env, "unwrapped", env)
        if not isinstance(env, MorphologyEnv) or not env.morphology.has_batch_kernel:
            raise TypeError(f"HillBatch needs a myomorph env whose morphology has a batch kernel (hill), got {env!r}")
        if env.timed_forces:
            raise ValueError("HillBatch: the env carries forces that act while stepping (HipForce); use EnvLoop")
        self.env, self.seed = env, seed
        self._c_functions = mujoco_c_functions() if compiled else None
        if self._c_functions is not None:  # the compiled loop drives the tendon kernel only
            env.reset(seed=seed)
            if env.morphology.batch_kernel([env.data]).tendon_step_args() is None:
                self._c_functions = None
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
        with timers_off():  # MuJoCo's profiling timers: no physics reads them (mujoco_lib)
            return self._run(controls, initial)

    def _run(self, controls, initial: dict[str, np.ndarray] | None) -> Trajectories:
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
        args = kernel.tendon_step_args() if self._c_functions is not None else None
        if args is not None:  # the sequence of the loop below, in one compiled call
            ptrs = np.array([d._address for d in datas], dtype=np.uint64)
            views = tuple(hk.typed_views([getattr(d, f) for d in datas]) for f in ("qpos", "qvel", "sensordata"))
            bounds = (self._bounds.low, self._bounds.high, float(MAX_VELOCITY))
            kernel._cur = _simulate(
                *(self._c_functions, model._address, ptrs, alive, frame_skip, split, fwdinv, energy),
                *(warnings, _WARNING_IDS, totals, args, kernel._cur, np.ascontiguousarray(controls)),
                *(views, (qpos, qvel, sensordata, force, activation), bounds),
            )
        else:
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

    @property
    def compiled(self) -> bool:
        """Whether ``simulate`` runs the compiled loop (which releases the GIL)."""
        return self._c_functions is not None

    def close(self) -> None:
        """Nothing to release (kept for the simulator interface)."""


def chunk_sizes(population: int, workers: int) -> list[int]:
    """How :class:`ThreadedHillBatch` cuts a population: ``workers`` large chunks (about 2/3 of
    it), then ``workers`` chunks of half their size, e.g. 36 on 2 threads: 12, 12, 6, 6. Threads
    take the next chunk as they finish one, so one slowed by another process takes fewer,
    while on idle cores each thread gets the same share; chunks of 6 keep the kernel's
    batch wide enough (its speed per simulation is flat from about 5 simulations on). One
    thread, or chunks of fewer than 3: one even chunk per thread."""
    small = population // (3 * workers)
    if workers == 1 or small < 3:
        return [len(c) for c in np.array_split(np.empty(population), min(workers, population)) if len(c)]
    large = [len(c) for c in np.array_split(np.empty(population - small * workers), workers)]
    return large + [small] * workers


class ThreadedHillBatch:
    """A population in chunks on threads, each thread simulating chunk after chunk with a
    :class:`HillBatch` of its own env and the compiled loop (which releases the GIL, so the
    chunks run on the cores at once, in one process); the same numbers as one
    :class:`HillBatch` of the whole population. The chunks (:func:`chunk_sizes`) are taken
    from a shared queue as threads come free, so a thread whose core is busy with other work
    does not hold the others up.

    Args:
        envs: one env per thread, built alike (e.g. ``make_env(**env_args)`` each).
        seed: the reset seed.
    """

    def __init__(self, envs, seed: int = 0) -> None:
        self._batches = [HillBatch(env, seed) for env in envs]
        if not all(b.compiled for b in self._batches):
            raise ValueError("ThreadedHillBatch needs the compiled loop (HillBatch.compiled); use ProcessPoolBatch")
        self.env = self._batches[0].env
        self.workers = len(self._batches)
        self._pool = ThreadPoolExecutor(self.workers)
        self.muscle_force = np.zeros((0, 0, 0))
        self.muscle_activation = np.zeros((0, 0, 0))

    def simulate(self, controls, initial: dict[str, np.ndarray] | None = None) -> Trajectories:
        """As :meth:`HillBatch.simulate`, the chunks on threads."""
        controls = np.asarray(controls, dtype=np.float64)
        if controls.ndim != 3:
            controls = self._batches[0]._check_controls(controls)  # raises, naming the shape
        ends = np.cumsum(chunk_sizes(len(controls), self.workers))
        chunks = [controls[a:b] for a, b in zip(np.concatenate([[0], ends[:-1]]), ends)]
        parts: list = [None] * len(chunks)
        taken = itertools.count()  # next() on it is atomic under the GIL

        def work(batch: HillBatch) -> None:
            while (k := next(taken)) < len(chunks):
                traj = batch.simulate(chunks[k], initial)
                parts[k] = (traj, batch.muscle_force, batch.muscle_activation)

        with timers_off():  # once for all threads (mujoco_lib)
            list(self._pool.map(work, self._batches[: len(chunks)]))  # list(): raises a thread's error
        self.muscle_force = np.concatenate([p[1] for p in parts])
        self.muscle_activation = np.concatenate([p[2] for p in parts])
        return Trajectories.concatenate([p[0] for p in parts])

    def close(self) -> None:
        self._pool.shutdown()


__all__ = ["HillBatch", "ThreadedHillBatch", "chunk_sizes", "mujoco_c_functions"]
