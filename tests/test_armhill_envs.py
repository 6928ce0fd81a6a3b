"""ArmHill envs in the registry: ids, limits, PD tuning, per-body morphology overrides."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

import myomorph
from myomorph.envs import TASKS, make_env
from myomorph.envs import TaskEntry
from myomorph.envs.domains.arm_hill import TAU_MAX as ARM_HILL_TAU_MAX
from myomorph.models import arm_hill
from myomorph.morphologies import Torque
from myomorph.tasks import SmoothReach

IDS = [f"myomorph/{t}-{m}-v0" for t in ("ArmHillSmoothReach", "ArmHillBallHit") for m in ("torque", "pd")]


def test_ids_and_episode_lengths():
    for env_id in IDS:
        assert env_id in myomorph.list_envs() and env_id in gym.registry
    assert gym.spec("myomorph/ArmHillSmoothReach-torque-v0").max_episode_steps == 90  # 0.9 s
    assert gym.spec("myomorph/ArmHillBallHit-pd-v0").max_episode_steps == 70  # 0.7 s
    env = gym.make("myomorph/ArmHillBallHit-torque-v0")
    u = env.unwrapped
    assert u.dt == pytest.approx(0.01) and u.model.opt.timestep == 0.001 and u.frame_skip == 10
    env.reset(seed=0)
    for _ in range(70):
        *_, term, trunc, _ = env.step(np.zeros(2))
    assert trunc and not term


@pytest.mark.parametrize("morph", ["torque", "pd"])
def test_torque_limit_is_the_provisional_value(morph):
    action = np.array([1.0, 1.0])  # PD: targets at the upper limits, far enough to saturate
    env = make_env("ArmHillSmoothReach", morph, task_kwargs={"qvel_noise": 0.0})
    env.reset(seed=0)
    info = env.step(action)[4]
    np.testing.assert_allclose(info["actuator"]["joint_torque"], ARM_HILL_TAU_MAX)
    env = make_env("ArmHillSmoothReach", morph, morphology_kwargs={"tau_max": 50.0})  # user's wins
    env.reset(seed=0)
    np.testing.assert_allclose(env.step(action)[4]["actuator"]["joint_torque"], 50.0)


def test_pd_tracks_a_step_without_overshoot():
    env = make_env("ArmHillSmoothReach", "pd", task_kwargs={"qvel_noise": 0.0})
    env.model.opt.gravity[:] = 0.0  # test tracking alone
    lo, hi = env.model.jnt_range[:2].T
    for joint in (0, 1):
        env.reset(seed=0)
        target = np.zeros(2)
        target[joint] = 0.8
        action = (target - 0.5 * (lo + hi)) / (0.5 * (hi - lo))
        np.testing.assert_allclose(env.morphology.target_angle(env.model, action), target, atol=1e-12)
        q = np.array([env.step(action)[0][joint] for _ in range(200)])
        assert abs(q[-1] - 0.8) < 0.01 * 0.8
        assert q.max() < 0.8 * 1.02
        assert np.argmax(q > 0.72) * env.dt < 0.3  # 90 % within 0.3 s


@pytest.fixture
def extra_task(monkeypatch):
    """A throwaway task family with overrides for ``muscle`` (a factory) and ``fake`` (an alias)."""
    entry = TaskEntry(
        arm_hill,
        SmoothReach,
        ("torque", "muscle", "fake"),
        90,
        "test only",
        morphology_defaults={"muscle": {"tau_max": 7.0}, "fake": {"tau_max": 5.0}},
        morphology_overrides={"muscle": lambda **kw: Torque(**kw), "fake": "torque"},
    )
    monkeypatch.setitem(TASKS, "ArmHillTestOnly", entry)
    return "ArmHillTestOnly"


def test_morphology_overrides_and_defaults(extra_task):
    env = make_env(extra_task, "muscle", task_kwargs={"qvel_noise": 0.0})
    assert isinstance(env.morphology, Torque) and env.morphology.name == "muscle"
    env.reset(seed=0)
    np.testing.assert_allclose(env.step(np.ones(2))[4]["actuator"]["joint_torque"], 7.0)
    alias = make_env(extra_task, "fake", task_kwargs={"qvel_noise": 0.0}, morphology_kwargs={"tau_max": [4.0, 3.0]})
    alias.reset(seed=0)
    np.testing.assert_allclose(alias.step(np.ones(2))[4]["actuator"]["joint_torque"], [4.0, 3.0])
    for e in (env, alias):  # both kinds pickle mid-episode
        clone = pickle.loads(pickle.dumps(e))
        a = np.array([0.3, -0.2])
        np.testing.assert_array_equal(e.step(a)[0], clone.step(a)[0])
    with pytest.raises(ValueError, match="muscle"):
        make_env(extra_task, "muscle", morphology_kwargs={"nonsense": 1})
    # the ArmReach envs are untouched: no overrides
    for name in ("ArmReachPrecise", "ArmReachFast"):
        assert not TASKS[name].morphology_overrides
