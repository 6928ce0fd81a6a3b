"""Smooth reaching switches MuJoCo's collision detection off (nothing can touch without the
ball); the trajectories are bit for bit those with it on."""

import mujoco
import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.envs.hill_batch import HillBatch
from myomorph.tasks.smooth_reach import can_collide

CONTACT = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


def test_can_collide_follows_mujoco_filter():
    xml = """<mujoco><worldbody>
      <body><freejoint/><geom size="0.1" contype="{a}" conaffinity="{b}"/></body>
      <body pos="1 0 0"><freejoint/><geom size="0.1" contype="{c}" conaffinity="{d}"/></body>
      </worldbody></mujoco>"""
    assert can_collide(mujoco.MjModel.from_xml_string(xml.format(a=1, b=1, c=1, d=1)))
    assert can_collide(mujoco.MjModel.from_xml_string(xml.format(a=1, b=0, c=0, d=1)))
    assert not can_collide(mujoco.MjModel.from_xml_string(xml.format(a=1, b=0, c=1, d=0)))
    assert not can_collide(mujoco.MjModel.from_xml_string(xml.format(a=2, b=1, c=2, d=1)))
    pair = xml.format(a=0, b=0, c=0, d=0).replace(
        "</worldbody>", "</worldbody><contact><pair geom1='a' geom2='b'/></contact>"
    )
    pair = pair.replace('<geom size="0.1"', '<geom name="a" size="0.1"', 1)
    pair = pair.replace(
        '<body pos="1 0 0"><freejoint/><geom size="0.1"', '<body pos="1 0 0"><freejoint/><geom name="b" size="0.1"'
    )
    assert can_collide(mujoco.MjModel.from_xml_string(pair))


def test_only_the_ball_task_keeps_collision_detection():
    reach = make_env(task="ArmHillSmoothReach", morphology="muscle").unwrapped.model
    ball = make_env(task="ArmHillBallHit", morphology="muscle").unwrapped.model
    assert reach.opt.disableflags & CONTACT and not ball.opt.disableflags & CONTACT
    assert not can_collide(reach) and can_collide(ball)


@pytest.mark.parametrize("morphology", ["muscle", "torque"])
def test_trajectories_equal_those_with_collision_detection(morphology):
    off = make_env(task="ArmHillSmoothReach", morphology=morphology).unwrapped
    on = make_env(task="ArmHillSmoothReach", morphology=morphology).unwrapped
    on.model.opt.disableflags &= ~CONTACT
    u = np.random.default_rng(2).uniform(
        off.action_space.low, off.action_space.high, (3, 40, off.action_space.shape[0])
    )
    if morphology == "muscle":
        a, b = HillBatch(off).simulate(u), HillBatch(on).simulate(u)
        for key in ("qpos", "qvel", "sensordata"):
            assert np.array_equal(getattr(a, key), getattr(b, key)), key
    else:
        for env in (off, on):
            env.reset(seed=0)
        for k in range(40):
            oa, ob = off.step(u[0, k])[0], on.step(u[0, k])[0]
            assert np.array_equal(oa, ob)
