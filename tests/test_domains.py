"""Body domains: the registry iterates over them; presets are looked up by (task, morphology)."""

import gymnasium as gym
import pytest

from myomorph.envs import TASKS, agent_preset, list_envs
from myomorph.envs.domains import DOMAINS, arm_hill, arm_mujoco


def test_the_registry_holds_exactly_the_declared_families():
    declared = [name for domain in DOMAINS for name in domain.tasks]
    assert len(declared) == len(set(declared))
    assert sorted(declared) == sorted(TASKS)
    ids = {f"myomorph/{t}-{m}-v0" for d in DOMAINS for t, e in d.tasks.items() for m in e.morphologies}
    assert ids == set(list_envs())
    assert all(i in gym.registry for i in ids)


def test_per_body_defaults_are_declared_once_in_their_domain():
    assert TASKS["ArmReachPrecise"].morphology_defaults["torque"] == {"tau_max": arm_mujoco.TAU_MAX}
    assert TASKS["ArmHillSmoothReach"].morphology_defaults["pd"]["tau_max"] == arm_hill.TAU_MAX
    env = gym.make("myomorph/ArmReachPrecise-lowpass-slow-v0").unwrapped
    assert list(env.morphology.tau_max) == [arm_mujoco.TAU_MAX] * 2


def test_agent_presets_by_task_and_morphology():
    assert agent_preset("ArmReachPrecise", "muscle", "paper") == arm_mujoco.PAPER_MUSCLE_AGENT
    assert agent_preset("ArmReachFast", "lowpass-fast", "paper") == arm_mujoco.PAPER_TORQUE_AGENT
    with pytest.raises(ValueError, match="no agent preset 'tonic'"):
        agent_preset("ArmReachPrecise", "muscle", "tonic")
    with pytest.raises(ValueError, match="unknown task"):
        agent_preset("Flying", "muscle", "paper")
    with pytest.raises(ValueError, match="known: none"):
        agent_preset("ArmHillSmoothReach", "muscle", "paper")


def test_torque_like_morphologies_need_their_limit():
    from myomorph.morphologies import make_morphology

    with pytest.raises(ValueError, match="tau_max is required"):
        make_morphology("torque")
    with pytest.raises(ValueError, match="kp and kd"):
        make_morphology("pd", tau_max=1.0)


OC_FAMILIES = sorted(name for name, entry in TASKS.items() if entry.task(**entry.task_defaults).has_episode_cost)


def test_oc_families_are_known():
    assert OC_FAMILIES == ["ArmHillBallHit", "ArmHillSmoothReach", "FullBodyJump", "FullBodySquat"]


@pytest.mark.parametrize("family", OC_FAMILIES)
def test_per_step_rewards_sum_to_the_batched_episode_cost(family):
    import numpy as np

    from myomorph.envs import make_env
    from myomorph.envs.batch import make_simulator

    args = {"task": family, "morphology": "torque", "task_kwargs": {"qvel_noise": 0.0}}
    env = make_env(**args)
    env.reset(seed=0)
    steps = 30
    controls = np.random.default_rng(1).uniform(-1, 1, (1, steps, env.action_space.shape[0]))
    rewards = [env.step(u)[1] for u in controls[0]]
    traj = make_simulator(args, seed=0, workers=1).simulate(controls)
    cost, _ = env.task.episode_cost(traj, env.model)
    assert sum(rewards) == pytest.approx(-cost[0], rel=1e-9, abs=1e-9)
    # the task's episode state survives a round trip (MPC and pickling restore it mid-episode)
    state = env.task.get_state()
    env.task.set_state(state)
    np.testing.assert_array_equal(env.task.get_state(), state)


def test_rl_tasks_have_no_episode_cost():
    from myomorph.envs import make_env
    from myomorph.optim.problem import task_cost

    with pytest.raises(ValueError, match="not an optimal-control task"):
        task_cost(make_env("ArmReachPrecise", "torque"))
