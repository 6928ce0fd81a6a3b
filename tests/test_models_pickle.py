"""A pickled body (inside a checkpoint) resumes in another checkout: its packaged MJCF is re-rooted."""

import dataclasses
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np

import myomorph.envs  # noqa: F401  (registers the ids)
from myomorph.models import arm_mujoco as arm
from myomorph.models.base import ASSETS, packaged_asset

GONE = Path("/a/worktree/that/is/gone/src/myomorph/models/assets")


def test_a_packaged_mjcf_of_another_checkout_unpickles_at_this_installation():
    body = dataclasses.replace(arm(), xml_path=GONE / "arm.xml")
    back = pickle.loads(pickle.dumps(body))
    assert back.xml_path == ASSETS / "arm.xml" and back.xml_path.is_file()
    assert dataclasses.replace(back, xml_path=body.xml_path) == body  # nothing else changes


def test_a_users_own_mjcf_keeps_its_path(tmp_path):
    own = tmp_path / "my_arm.xml"
    assert packaged_asset(own) == own
    assert packaged_asset(GONE / "not_a_packaged_file.xml") == GONE / "not_a_packaged_file.xml"
    body = dataclasses.replace(arm(), xml_path=own)
    assert pickle.loads(pickle.dumps(body)).xml_path == own


def test_an_env_checkpointed_in_a_removed_checkout_resumes_on_the_same_trajectory():
    env = gym.make("myomorph/ArmReachPrecise-muscle-v0").unwrapped
    env.reset(seed=3)
    actions = np.random.default_rng(0).uniform(0, 1, size=(10, env.action_space.shape[0]))
    for a in actions[:5]:
        env.step(a)
    # as if this env had been built in a worktree since removed (the ledger's queues)
    env._init_args["body"] = dataclasses.replace(env._init_args["body"], xml_path=GONE / "arm.xml")
    clone = pickle.loads(pickle.dumps(env))
    for a in actions[5:]:
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        assert np.array_equal(o1, o2) and r1 == r2
