"""HillBatch (myomorph.envs.hill_batch) equals stepping the env once per sequence."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

pytest.importorskip("numba")

from myomorph.envs import MorphologyEnv  # noqa: E402
from myomorph.morphologies.hill import HillMuscle, hill_test_arm  # noqa: E402
from myomorph.envs.hill_batch import HillBatch  # noqa: E402
from myomorph.envs.batch import EnvLoop  # noqa: E402
from myomorph.tasks import Reaching  # noqa: E402


@dataclass(frozen=True)
class Sensors:
    """Adds a few sensors (picklable, applied like a perturbation) so sensordata has columns."""

    actuator: bool = True

    def apply(self, spec: mujoco.MjSpec) -> None:
        def add(kind, objtype, name):
            s = spec.add_sensor()
            s.type, s.objtype, s.objname = kind, objtype, name

        add(mujoco.mjtSensor.mjSENS_TENDONPOS, mujoco.mjtObj.mjOBJ_TENDON, "SF")
        add(mujoco.mjtSensor.mjSENS_TENDONVEL, mujoco.mjtObj.mjOBJ_TENDON, "BE")
        add(mujoco.mjtSensor.mjSENS_FRAMEPOS, mujoco.mjtObj.mjOBJ_SITE, "hand")
        add(mujoco.mjtSensor.mjSENS_JOINTACTFRC, mujoco.mjtObj.mjOBJ_JOINT, "elbow")
        if self.actuator:
            add(mujoco.mjtSensor.mjSENS_ACTUATORFRC, mujoco.mjtObj.mjOBJ_ACTUATOR, "EF")


def make(morph: HillMuscle | None = None, integrator: str | None = None, sensors: bool = True) -> MorphologyEnv:
    morph = morph if morph is not None else HillMuscle()
    env = MorphologyEnv(
        hill_test_arm(),
        morph,
        Reaching(qvel_noise=0.01),
        perturbations=[Sensors(not morph.constant_lever_arms)] if sensors else [],
    )
    if integrator is not None:
        env.model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator}")
    return env


def stimulations(pop: int, steps: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    u = rng.uniform(0.0, 1.0, (pop, steps, 6)) ** 2
    u[0] = 0.0  # one passive member
    if pop > 1:  # and one driven into the shoulder's joint limit (a constraint in the solver)
        u[1, :, [0, 2, 4]], u[1, :, [1, 3, 5]] = 1.0, 0.0
    return u


def assert_same(a, b):
    for field in ("qpos", "qvel", "sensordata", "diverged"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert a.dt == b.dt


@pytest.mark.parametrize(
    "kwargs, integrator",
    [
        ({}, None),  # the test arm's RK4: mj_fwdPosition, mj_fwdVelocity, mj_step per physics step
        ({}, "EULER"),  # mj_step1 / mj_step2
        ({}, "IMPLICITFAST"),
        ({"constant_lever_arms": True}, None),
        ({"ablate": ("fl", "fv", "activation")}, "EULER"),
        ({"coupling": "start", "method": "euler", "n_substeps": 5}, None),
    ],
)
def test_batch_is_bit_identical_to_the_env_loop(kwargs, integrator):
    env = make(HillMuscle(**kwargs), integrator)
    assert env.model.nsensordata > 0
    u = stimulations(4, 60)
    batch = HillBatch(env, seed=5)
    got = batch.simulate(u)
    assert got.qpos.shape == (4, 61, env.model.nq) and got.sensordata.shape == (4, 61, env.model.nsensordata)
    assert not got.diverged.any()
    assert_same(got, EnvLoop(env, seed=5).simulate(u))
    assert np.abs(got.qpos[1:, -1] - got.qpos[0, -1]).max() > 0.05  # the members did move apart
    assert got.qpos[1, :, 0].max() > env.model.jnt_range[0, 1] - 1e-3  # at the limit
    # the recorded muscle forces are the env's observation at each control step
    env.reset(seed=5)
    forces = [env.actuator_state()["force"].copy()]
    for a in u[2]:
        forces.append(env.step(a)[4]["actuator"]["force"].copy())
    np.testing.assert_array_equal(batch.muscle_force[2], np.array(forces))


def test_batch_from_a_mid_episode_state_and_repeated_calls():
    env = make()
    env.reset(seed=2)
    for a in stimulations(1, 12, seed=3)[0]:
        env.step(a)
    initial = env.get_sim_state()
    u = stimulations(3, 20, seed=4)
    batch = HillBatch(env)
    first = batch.simulate(u, initial=initial)
    assert_same(first, EnvLoop(env).simulate(u, initial=initial))
    assert_same(batch.simulate(u, initial=initial), first)  # reusing the batch's MjData copies
    smaller = batch.simulate(u[:2], initial=initial)
    np.testing.assert_array_equal(smaller.qpos, first.qpos[:2])


def test_batch_checks_its_inputs():
    env = make(sensors=False)
    batch = HillBatch(env)
    with pytest.raises(ValueError, match="shape"):
        batch.simulate(np.zeros((2, 5, 4)))
    with pytest.raises(ValueError, match="NaN"):
        batch.simulate(np.full((1, 2, 6), np.nan))
    out = batch.simulate(np.full((1, 3, 6), 7.0))  # clipped to [0, 1], as the env clips actions
    np.testing.assert_array_equal(out.qpos, batch.simulate(np.ones((1, 3, 6))).qpos)
    with pytest.raises(TypeError, match="hill"):
        HillBatch(MorphologyEnv(hill_test_arm(), "torque", Reaching(), morphology_kwargs={"tau_max": 30.0}))


@pytest.mark.parametrize("task", ["BallHit", "SmoothReach"])
def test_batch_on_arm_hill(task):
    """ArmHill (Euler: the mj_step1 / mj_step2 path) with its sensors; BallHit has ball contacts,
    where the solver's warm start matters."""
    from myomorph.models import arm_hill
    from myomorph import tasks

    env = MorphologyEnv(arm_hill(), HillMuscle(), getattr(tasks, task)())
    u = stimulations(3, 70, seed=1)
    got = HillBatch(env).simulate(u)
    assert_same(got, EnvLoop(env).simulate(u))
    assert env.model.nsensordata == (13 if task == "BallHit" else 7)


@pytest.mark.parametrize(
    "kwargs, integrator",
    [
        ({}, None),  # RK4: the compiled mj_step sequence
        ({}, "EULER"),  # mj_step1 / mj_step2
        ({}, "IMPLICITFAST"),
        ({"ablate": ("fl", "fv", "activation")}, "EULER"),
        ({"coupling": "start", "method": "euler", "n_substeps": 5}, None),
    ],
)
def test_compiled_loop_equals_the_python_loop(kwargs, integrator):
    """The compiled control step (MuJoCo's C functions called from numba) makes the Python
    loop's calls in the same order: the same trajectories and muscle forces, bit for bit."""
    env = make(HillMuscle(**kwargs), integrator)
    fast, slow = HillBatch(env, seed=5), HillBatch(env, seed=5, compiled=False)
    assert fast.compiled and not slow.compiled
    u = stimulations(4, 60)
    got = fast.simulate(u)
    assert_same(got, slow.simulate(u))
    np.testing.assert_array_equal(fast.muscle_force, slow.muscle_force)
    np.testing.assert_array_equal(fast.muscle_activation, slow.muscle_activation)
    assert np.abs(got.qpos[1:, -1] - got.qpos[0, -1]).max() > 0.05  # the members did move apart


def test_constant_lever_arms_take_the_python_loop():
    assert not HillBatch(make(HillMuscle(constant_lever_arms=True))).compiled


def test_compiled_loop_flags_mujoco_warnings_as_the_env_does():
    """A start state MuJoCo rejects (huge velocities: its divergence warning on the first
    physics step) stops each rollout where the env's step stops, flagged as diverged."""
    env = make()
    env.reset(seed=1)
    env.data.qvel[:] = 1e11
    initial = env.get_sim_state()
    u = stimulations(3, 5)
    fast, slow = (
        HillBatch(env).simulate(u, initial=initial),
        HillBatch(env, compiled=False).simulate(u, initial=initial),
    )
    assert fast.diverged.all()
    assert_same(fast, slow)
    assert_same(fast, EnvLoop(env).simulate(u, initial=initial))


def test_threaded_batch_equals_one_batch():
    """ThreadedHillBatch (chunks on threads, each a HillBatch of its own env) gives the numbers
    of one HillBatch of the whole population; make_simulator picks it for the Hill arm."""
    from myomorph.envs import make_env
    from myomorph.envs.batch import make_simulator
    from myomorph.envs.hill_batch import ThreadedHillBatch

    args = {"task": "ArmHillSmoothReach", "morphology": "muscle"}
    threaded = make_simulator(args, seed=3, workers=2)
    try:
        assert isinstance(threaded, ThreadedHillBatch)
        one = HillBatch(make_env(**args), seed=3, compiled=False)
        for pop in (5, 20):  # one chunk per thread; chunks 7, 7, 3, 3 from the queue
            u = stimulations(pop, 25, seed=pop)
            got = threaded.simulate(u)
            assert_same(got, one.simulate(u))
            np.testing.assert_array_equal(threaded.muscle_force, one.muscle_force)
            np.testing.assert_array_equal(threaded.muscle_activation, one.muscle_activation)
        with pytest.raises(ValueError, match="shape"):
            threaded.simulate(np.zeros((2, 5, 4)))
    finally:
        threaded.close()


@pytest.mark.parametrize("task", ["ArmHillBallHit", "FullBodySquat"])
def test_compiled_loop_on_registered_bodies_with_contacts(task):
    """RK4 with contacts (the ball, the feet on the ground): the solver's warm start and the
    skipped first position stage of each control step leave the numbers as the Python loop's."""
    from myomorph.envs import make_env

    env = make_env(task=task, morphology="muscle")
    n = env.action_space.shape[0]
    u = np.random.default_rng(4).uniform(0.0, 0.6, size=(3, 12, n))
    fast, slow = HillBatch(env, seed=1), HillBatch(env, seed=1, compiled=False)
    assert fast.compiled
    assert_same(fast.simulate(u), slow.simulate(u))
    if task == "FullBodySquat":
        assert env.unwrapped.data.ncon > 0  # standing on the ground


def test_chunk_sizes():
    """Large chunks first, then half-size ones, one of each per thread (equal shares on idle
    cores); small populations and one thread: one even chunk per thread."""
    from myomorph.envs.hill_batch import chunk_sizes

    assert chunk_sizes(36, 2) == [12, 12, 6, 6]
    assert chunk_sizes(36, 1) == [36]
    assert chunk_sizes(5, 2) == [3, 2] and chunk_sizes(1, 4) == [1]
    for pop in range(1, 120):
        for workers in (1, 2, 3, 4):
            sizes = chunk_sizes(pop, workers)
            assert sum(sizes) == pop and min(sizes) >= 1
            if len(sizes) > workers:
                assert len(sizes) == 2 * workers and min(sizes) >= 3
                shares = [sizes[i] + sizes[i + workers] for i in range(workers)]
                assert max(shares) - min(shares) <= 1


def test_cma_es_generations_through_the_threaded_batch_equal_the_env_loop():
    """A fixed CMA-ES run on the Hill arm (the benchmark's problem, 2 generations of 36): every
    candidate's trajectory and cost from make_simulator's threaded batch equal the plain
    env.step loop's, and CMA-ES fed either proposes the same next population."""
    from myomorph.envs.batch import EnvLoop
    from myomorph.optim import cmaes
    from myomorph.optim.config import OCConfig
    from myomorph.optim.problem import ControlProblem

    args = {"task": "ArmHillSmoothReach", "morphology": "muscle"}
    fast = ControlProblem(args, duration=0.9, c=0.3, workers=2)
    slow = ControlProblem(args, duration=0.9, c=0.3, workers=2)
    try:
        slow.close()
        slow.simulator = EnvLoop(slow.env, seed=slow.seed)
        states = [cmaes.start(fast.dim, OCConfig.x0, OCConfig.sigma, 36, seed=1) for _ in range(2)]
        for _ in range(2):
            xs = [np.array(s.es.ask()) for s in states]
            np.testing.assert_array_equal(xs[0], xs[1])
            (c_fast, t_fast), (c_slow, t_slow) = fast.evaluate(xs[0]), slow.evaluate(xs[1])
            assert_same(t_fast, t_slow)
            np.testing.assert_array_equal(c_fast, c_slow)
            for s, x, c in zip(states, xs, (c_fast, c_slow)):
                s.es.tell(list(x), c.tolist())
        assert np.ptp(c_fast) > 0  # candidates that differ
    finally:
        fast.close()
