"""``info["actuator"]`` is computed on first access, with the values of its own step."""

import pickle
from collections.abc import Mapping

import gymnasium as gym
import numpy as np
import pytest

import myomorph
from myomorph.envs.actuator_info import ActuatorInfo

# one env per morphology and body (the task does not change info["actuator"])
IDS = sorted(
    {i for i in myomorph.list_envs() if i.startswith("myomorph/ArmReachPrecise-")}
    | {i for i in myomorph.list_envs() if "Hill" in i and "muscle" in i}
    | {i for i in myomorph.list_envs() if "Hill" in i and "torque" in i}
)


@pytest.mark.parametrize("env_id", IDS)
def test_lazy_actuator_info_equals_eager_values_of_its_step(env_id):
    lazy_env, eager_env = gym.make(env_id), gym.make(env_id)
    lazy_env.reset(seed=3)
    eager_env.reset(seed=3)
    actions = np.random.default_rng(0).uniform(
        lazy_env.action_space.low, lazy_env.action_space.high, (4, *lazy_env.action_space.shape)
    )
    kept, expected = [], []
    for a in actions:
        kept.append(lazy_env.step(a)[4]["actuator"])  # read only after the later steps
        obs, *_ = eager_env.step(a)
        env = eager_env.unwrapped
        expected.append(env.morphology.actuator_info(env.model, env.data, obs[env._morph_slice]))
    for got, want in zip(kept, expected):
        assert isinstance(got, Mapping)
        assert list(got) == list(want) and len(got) == len(want)
        for key in want:
            assert got[key].dtype == want[key].dtype
            assert np.array_equal(got[key], want[key]), key
            assert got[key].tobytes() == want[key].tobytes(), key  # bit for bit
        assert pickle.loads(pickle.dumps(got)).keys() == want.keys()


def test_actuator_info_is_read_only_and_lazy():
    env = gym.make("myomorph/ArmReachPrecise-muscle-v0")
    env.reset(seed=0)
    for _ in range(2):  # Gymnasium's passive checker compares the first two steps' infos
        env.step(env.action_space.sample())
    info = env.step(env.action_space.sample())[4]["actuator"]
    assert isinstance(info, ActuatorInfo) and not info.computed  # nothing computed yet
    with pytest.raises(TypeError):
        info["force"] = np.zeros(4)
    assert set(info) == {"joint_torque", "activation", "length", "velocity", "force"}
    assert info.computed
    # the muscle arrays are views of the observation, as before
    obs = env.unwrapped._last_obs
    assert np.shares_memory(info["force"], obs)
    assert dict(info)["force"] is info["force"]


@pytest.mark.parametrize("morphology", ["torque", "pd", "lowpass-fast"])
def test_joint_motors_keep_a_plain_dict(morphology):
    env = gym.make(f"myomorph/ArmReachPrecise-{morphology}-v0")
    env.reset(seed=0)
    assert type(env.step(env.action_space.sample())[4]["actuator"]) is dict


def test_reference_muscle_keeps_eager_info():
    env = gym.make("myomorph/ArmReachPrecise-muscle-v0", morphology_kwargs={"implementation": "reference"})
    env.reset(seed=0)
    info = env.step(env.action_space.sample())[4]["actuator"]
    assert type(info) is dict  # its joint_torque is not the generic one


def test_vector_env_stacks_actuator_arrays_as_before():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("myomorph/ArmReachPrecise-muscle-v0")] * 2)
    envs.reset(seed=0)
    info = envs.step(envs.action_space.sample())[4]
    assert isinstance(info["actuator"], dict)
    assert info["actuator"]["force"].shape == (2, 4)
    assert info["actuator"]["joint_torque"].shape == (2, 2)
    envs.close()


def test_actuator_info_behaves_as_a_dict():
    env = gym.make("myomorph/ArmHillSmoothReach-muscle-v0")
    env.reset(seed=0)
    info = env.step(env.action_space.sample())[4]["actuator"]
    assert isinstance(info, ActuatorInfo)
    plain = {**info}
    assert plain.keys() == {"joint_torque", "activation", "length", "velocity", "force"}
    assert info == plain and "force" in info and isinstance(info.copy(), dict)
    assert info.get("nothing") is None and len(info) == 5
    for method in ("clear", "popitem"):
        with pytest.raises(TypeError):
            getattr(info, method)()
    with pytest.raises(TypeError):
        info.update(a=1)
