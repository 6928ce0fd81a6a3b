"""MPC closes the loop (optim/mpc.py, tail="plan"): never worse than its warm-start plan on the
nominal plant, better than the plan run open loop on a plant with an unknown load."""

import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop
from myomorph.optim.mpc import closed_loop
from myomorph.optim.problem import task_cost
from myomorph.perturbations import AddedMass

STEPS = 30  # a 0.3 s prefix of the reach keeps the test small; the cost sums over its steps


def _plan(morphology):
    """A fixed, smooth but poor warm start: flexor-biased ramps (muscle) / torque ramps (torque)."""
    t = np.linspace(0.0, 1.0, STEPS)[:, None]
    if morphology == "muscle":  # SF, SE, EF, EE, BF, BE
        return np.clip(np.array([0.5, 0.05, 0.4, 0.05, 0.3, 0.05]) * (0.5 + t), 0.0, 1.0)
    return np.array([0.35, 0.2]) * (1.2 - 0.5 * t)  # torque actions in [-1, 1] (x tau_max)


def _open_loop_cost(args, plant, plan, seed):
    cost = task_cost(make_env(**args))
    return float(np.asarray(cost(EnvLoop(make_env(**plant), seed).simulate(plan[None]))[0])[0])


@pytest.mark.parametrize("morphology", ["muscle", "torque"])
def test_nominal_mpc_is_never_worse_than_its_plan(morphology):
    args = {"task": "ArmHillSmoothReach", "morphology": morphology}
    plan = _plan(morphology)
    warm = _open_loop_cost(args, args, plan, seed=3)
    result = closed_loop(args, plan, t_pred=0.1, maxeval_extra=0, seed=3)
    assert result.cost <= warm + 1e-9 * abs(warm)
    assert result.cost < warm  # and a poor plan is improved
    # each solve's predicted cost is non-increasing: the plan it keeps is the one it predicted
    solves = np.array(result.solve_costs)
    assert np.all(np.diff(solves) <= 1e-9 * np.abs(solves[1:]))
    assert solves[-1] == pytest.approx(result.cost, rel=1e-12)


@pytest.mark.parametrize("morphology", ["muscle", "torque"])
def test_loaded_mpc_beats_the_plan_run_open_loop(morphology):
    args = {"task": "ArmHillSmoothReach", "morphology": morphology}
    plant = {**args, "perturbations": [AddedMass("forearm", 2.0, (0.17, 0.0, 0.0))]}
    plan = _plan(morphology)
    open_loop = _open_loop_cost(args, plant, plan, seed=3)
    result = closed_loop(args, plan, t_pred=0.1, maxeval_extra=0, seed=3, plant_args=plant)
    assert result.cost < open_loop


def test_tail_is_checked():
    with pytest.raises(ValueError, match="tail"):
        closed_loop({"task": "ArmHillSmoothReach", "morphology": "torque"}, _plan("torque"), tail="terminal")


def test_the_budget_is_2n_plus_1_plus_extra_and_a_smaller_maxeval_is_refused():
    args = {"task": "ArmHillSmoothReach", "morphology": "muscle"}
    plan = _plan("muscle")[:10]  # 10 steps; one 0.1 s knot x 6 muscles per window: n = 6
    result = closed_loop(args, plan, t_pred=0.1, maxeval_extra=2, seed=3)
    assert 10 <= result.evaluations <= 10 * (2 * 6 + 1 + 2)
    with pytest.raises(ValueError, match=r"maxeval 12 is below the 2n \+ 1 = 13 .*n = 1 knots x 6 commands"):
        closed_loop(args, plan, t_pred=0.1, maxeval=12, seed=3)
    with pytest.raises(ValueError, match="maxeval_extra"):
        closed_loop(args, plan, maxeval_extra=-1)


@pytest.mark.parametrize(
    "task, morphology",
    [("ArmHillSmoothReach", "muscle"), ("ArmHillSmoothReach", "torque"), ("FullBodySquat", "torque")],
)
def test_prefetching_bobyqas_first_points_changes_no_number(task, morphology):
    args = {"task": task, "morphology": morphology}
    env = make_env(**args)
    low, high = env.action_space.low, env.action_space.high
    # 12 steps: the arm's ramps, or the FullBody's motors at zero torque (its squat begins to sag)
    plan = _plan(morphology)[:12] if task.startswith("Arm") else np.tile((low + high) / 2, (12, 1))
    one = closed_loop(args, plan, t_pred=0.1, maxeval_extra=1, seed=3, prefetch=False)
    batched = closed_loop(args, plan, t_pred=0.1, maxeval_extra=1, seed=3, prefetch=True)
    assert batched.cost == one.cost and batched.evaluations == one.evaluations
    assert batched.solve_costs == one.solve_costs
    assert np.array_equal(batched.trajectory.qpos, one.trajectory.qpos)


@pytest.mark.parametrize("morphology", ["muscle", "torque"])
def test_a_closed_loop_resumed_from_its_step_state_gives_the_uninterrupted_numbers(morphology):
    args = {"task": "ArmHillSmoothReach", "morphology": morphology}
    plant = {**args, "perturbations": [AddedMass("forearm", 1.0, (0.17, 0.0, 0.0))]}
    plan = _plan(morphology)[:15]
    states = []
    straight = closed_loop(args, plan, t_pred=0.1, maxeval_extra=1, seed=3, plant_args=plant, on_step=states.append)
    assert [s["step"] for s in states] == list(range(1, 16))
    resumed = closed_loop(args, plan, t_pred=0.1, maxeval_extra=1, seed=3, plant_args=plant, resume=states[6])
    assert resumed.cost == straight.cost and resumed.evaluations == straight.evaluations
    assert resumed.solve_costs == straight.solve_costs
    assert np.array_equal(resumed.controls, straight.controls)
    assert np.array_equal(resumed.trajectory.qpos, straight.trajectory.qpos)
