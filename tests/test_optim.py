"""Batched rollouts, knot controls, CMA-ES and MPC on the MuJoCo arm."""

import pickle

import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop, NativeBatch, ProcessPoolBatch
from myomorph.optim import ControlProblem, KnotControls
from myomorph.optim import cmaes, mpc
from myomorph.perturbations import AddedMass

ARGS = {"task": "ArmReachPrecise", "task_kwargs": {"qvel_noise": 0.0}}
TARGET = np.array([1.0, 0.5])


def hold_cost(traj):
    """Reach and hold the joint angles TARGET (a test cost with a known good solution)."""
    q, v = traj.qpos[:, 1:, :2], traj.qvel[:, 1:, :2]
    return ((q - TARGET) ** 2).sum(axis=(1, 2)) + 0.01 * (v**2).sum(axis=(1, 2)), {}


def _controls(env, rng, pop=5, steps=40):
    lo, hi = env.action_space.low, env.action_space.high
    return rng.uniform(lo, hi, size=(pop, steps, lo.size))


@pytest.mark.parametrize("morphology", ["torque", "pd", "lowpass-fast", "lowpass-slow", "muscle"])
def test_native_rollout_is_bit_identical_to_the_env_loop(morphology, rng):
    env = make_env(morphology=morphology, **ARGS)
    u = _controls(env, rng)
    a = NativeBatch(env, seed=4, nthread=2).simulate(u)
    b = EnvLoop(make_env(morphology=morphology, **ARGS), seed=4).simulate(u)
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.qvel, b.qvel)
    assert not a.diverged.any()


def test_process_pool_equals_the_loop_for_python_stepped_muscle(rng):
    args = {**ARGS, "morphology": "muscle", "morphology_kwargs": {"implementation": "reference"}}
    env = make_env(**args)
    u = _controls(env, rng, pop=4, steps=20)
    pool = ProcessPoolBatch(args, seed=2, workers=2)
    try:
        a = pool.simulate(u)
    finally:
        pool.close()
    b = EnvLoop(env, seed=2).simulate(u)
    np.testing.assert_array_equal(a.qpos, b.qpos)


def test_simulating_from_a_state_continues_the_env(rng):
    env = make_env(morphology="muscle", **ARGS)
    env.reset(seed=0)
    u = _controls(env, rng, pop=1, steps=30)[0]
    for a in u[:10]:
        env.step(a)
    state = env.get_sim_state()
    pred = NativeBatch(make_env(morphology="muscle", **ARGS), seed=0, nthread=1).simulate(u[None, 10:], state)
    for a in u[10:]:
        env.step(a)
    np.testing.assert_array_equal(pred.qpos[0, -1], env.data.qpos)


def test_diverged_rollouts_get_a_finite_counted_penalty():
    args = {**ARGS, "morphology": "torque", "morphology_kwargs": {"tau_max": 1e14}}
    problem = ControlProblem(args, duration=0.3, c=0.1, cost=hold_cost, workers=1, divergence_penalty=1e6)
    costs, traj = problem.evaluate(np.ones((3, problem.dim)))
    assert traj.diverged.all() and np.all(costs == 1e6) and problem.diverged == 3


def test_knot_controls_hold_and_linear():
    hold = KnotControls(np.array([-1.0]), np.array([1.0]), duration=0.9, c=0.3, control_dt=0.01)
    assert hold.n_knots == 3 and hold.steps == 90
    u = hold.controls(np.array([0.0, 0.5, 1.0]))[0, :, 0]
    np.testing.assert_array_equal(u[:30], -1.0)
    np.testing.assert_array_equal(u[30:60], 0.0)
    np.testing.assert_array_equal(u[60:], 1.0)
    lin = KnotControls(np.array([0.0]), np.array([1.0]), duration=0.9, c=0.3, control_dt=0.01, interpolation="linear")
    v = lin.controls(np.array([0.0, 1.0, 1.0, 0.0]))[0, :, 0]
    assert lin.n_knots == 4 and v[0] == 0.0 and v[15] == pytest.approx(0.5) and v[30] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="finer"):
        KnotControls(np.zeros(1), np.ones(1), duration=0.9, c=0.001, control_dt=0.01)
    with pytest.raises(ValueError, match="interpolation"):
        KnotControls(np.zeros(1), np.ones(1), duration=0.9, c=0.3, control_dt=0.01, interpolation="cubic")


def _problem(morphology="torque"):
    return ControlProblem({**ARGS, "morphology": morphology}, duration=0.6, c=0.15, cost=hold_cost, workers=2)


def test_cmaes_improves_and_is_reproducible():
    a = cmaes.optimize(_problem(), generations=12, popsize=12, seed=5)
    b = cmaes.optimize(_problem(), generations=12, popsize=12, seed=5)
    c = cmaes.optimize(_problem(), generations=12, popsize=12, seed=6)
    assert [r["best_cost"] for r in a.history] == [r["best_cost"] for r in b.history]
    assert a.best_cost != c.best_cost
    assert a.best_cost < 0.5 * a.history[0]["generation_best"]
    assert all(x["best_cost"] >= y["best_cost"] for x, y in zip(a.history, a.history[1:]))
    assert a.evaluations == 12 * 12


def test_cmaes_resumes_exactly_from_a_pickled_state():
    straight = cmaes.optimize(_problem(), generations=10, popsize=10, seed=7)
    half = cmaes.optimize(_problem(), generations=5, popsize=10, seed=7)
    np.random.seed(123)  # someone else touches NumPy's global RNG in between
    resumed = cmaes.optimize(_problem(), generations=10, state=pickle.loads(pickle.dumps(half)))
    assert [r["best_cost"] for r in resumed.history] == [r["best_cost"] for r in straight.history]
    np.testing.assert_array_equal(resumed.best_x, straight.best_x)


def test_cmaes_rejects_bad_settings():
    with pytest.raises(ValueError, match="sigma"):
        cmaes.start(4, 0.5, sigma=0.0, popsize=10, seed=1)
    with pytest.raises(ValueError, match="nonzero"):
        cmaes.start(4, 0.5, sigma=0.2, popsize=10, seed=0)


def test_mpc_corrects_an_unknown_load_that_defeats_the_open_loop_plan():
    problem = _problem()
    best = cmaes.optimize(problem, generations=15, popsize=12, seed=3)
    plan = problem.param.controls(best.best_x)[0]
    args = {**ARGS, "morphology": "torque"}
    plant = {**args, "perturbations": [AddedMass("forearm", 1.0, pos=(0.25, 0.0, 0.0))]}
    open_loop = hold_cost(EnvLoop(make_env(**plant)).simulate(plan[None]))[0][0]
    nominal = hold_cost(EnvLoop(make_env(**args)).simulate(plan[None]))[0][0]
    assert nominal == pytest.approx(best.best_cost)
    closed = mpc.closed_loop(args, plan, t_pred=0.2, plant_args=plant, cost=hold_cost)
    assert closed.cost < open_loop
    assert closed.controls.shape == plan.shape and closed.evaluations > 0


def test_added_mass_changes_the_body_mass():
    base = make_env(morphology="torque", **ARGS)
    loaded = make_env(morphology="torque", perturbations=[AddedMass("forearm", 2.0)], **ARGS)
    fid = base.model.body("forearm").id
    assert loaded.model.body_mass[fid] == pytest.approx(base.model.body_mass[fid] + 2.0)
    with pytest.raises(ValueError, match="no body"):
        make_env(morphology="torque", perturbations=[AddedMass("tail", 1.0)], **ARGS)


@pytest.mark.parametrize("task", ["ArmHillSmoothReach", "ArmHillBallHit"])
def test_batched_cost_equals_the_env_rewards(task, rng):
    from myomorph.optim import task_cost

    env = make_env(task, "torque")
    u = _controls(env, rng, pop=3, steps=env.task.max_episode_steps if hasattr(env.task, "max_episode_steps") else 50)
    u = u[:, :50]
    batch = NativeBatch(env, seed=0, nthread=2).simulate(u)
    loop = EnvLoop(make_env(task, "torque"), seed=0).simulate(u)
    np.testing.assert_array_equal(batch.sensordata, loop.sensordata)  # sensors of the same instants
    costs = task_cost(env)(batch)[0]
    for p in range(3):
        e = make_env(task, "torque")
        e.reset(seed=0)
        total = 0.0
        for a in u[p]:
            _, r, term, _, _ = e.step(a)
            total += r
            if term:
                break
        assert costs[p] == pytest.approx(-total, rel=1e-9, abs=1e-9)


def test_hill_arm_rollouts_are_the_same_in_a_process_pool(rng):
    from myomorph.envs.batch import make_simulator

    args = {"task": "ArmHillSmoothReach", "morphology": "muscle"}
    u = rng.uniform(0, 1, size=(4, 15, 6))
    pool = make_simulator(args, seed=0, workers=2)
    try:
        a = pool.simulate(u)
    finally:
        pool.close()
    b = make_simulator(args, seed=0, workers=1).simulate(u)
    c = EnvLoop(make_env(**args), seed=0).simulate(u)
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(b.qpos, c.qpos)
