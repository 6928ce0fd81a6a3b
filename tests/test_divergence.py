"""Divergence is caught on the control step it happens, by one physical check (hardening, item 8)."""

import numpy as np

from myomorph.envs import make_env
from myomorph.health import JOINT_MARGIN, MAX_VELOCITY, StateBounds
from myomorph.envs.batch import make_simulator


def test_a_huge_torque_is_flagged_on_its_first_step():
    env = make_env("ArmReachPrecise", "torque", morphology_kwargs={"tau_max": 1e6})
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.ones(2))
    assert info["diverged"] and terminated and "out of bounds" in info["divergence"]
    assert reward == env.divergence_penalty


def test_a_healthy_episode_is_not_flagged():
    env = make_env("ArmReachPrecise", "torque")
    env.reset(seed=0)
    for _ in range(200):
        *_, info = env.step(np.ones(2))
        assert not info["diverged"]


def test_bounds_follow_the_joint_ranges():
    env = make_env("ArmReachPrecise", "torque")
    bounds = StateBounds(env.model)
    lo, hi = env.model.jnt_range[0]
    qpos, qvel = env.data.qpos.copy(), np.zeros(env.model.nv)
    assert not bounds.bad(qpos, qvel)
    qpos[0] = hi + 0.9 * JOINT_MARGIN
    assert not bounds.bad(qpos, qvel)
    qpos[0] = hi + 1.1 * JOINT_MARGIN
    assert bounds.bad(qpos, qvel) and "shoulder" in bounds.describe(qpos, qvel)
    qpos[0], qvel[1] = 0.0, 2 * MAX_VELOCITY
    assert bounds.bad(qpos, qvel) and "velocity" in bounds.describe(qpos, qvel)
    qvel[1] = np.nan
    assert bounds.bad(qpos, qvel)
    batch = np.zeros((3, 4, env.model.nq))
    batch[1, 2, 0] = 1e9
    assert bounds.bad(batch, np.zeros((3, 4, env.model.nv))).tolist() == [
        [False] * 4,
        [False, False, True, False],
        [False] * 4,
    ]


def test_native_batch_flags_what_the_env_flags():
    args = {
        "task": "ArmHillSmoothReach",
        "morphology": "torque",
        "morphology_kwargs": {"tau_max": 1e6},
        "task_kwargs": {"qvel_noise": 0.0},
    }
    controls = np.zeros((2, 5, 2))
    controls[0] = 1.0
    traj = make_simulator(args, seed=0, workers=1).simulate(controls)
    env = make_env(**args)
    flagged = []
    for u in controls:
        env.reset(seed=0)
        flagged.append(any(env.step(a)[4]["diverged"] for a in u))
    assert traj.diverged.tolist() == flagged == [True, False]


def test_the_hill_batch_stops_a_rollout_that_leaves_the_bounds():
    from myomorph.tasks.smooth_reach import REST_POSTURE

    args = {"task": "ArmHillSmoothReach", "morphology": "muscle", "task_kwargs": {"qvel_noise": 0.0}}
    batch = make_simulator(args, seed=0, workers=1)
    shoulder = batch.env.model.joint("shoulder").qposadr[0]
    batch._bounds.high[shoulder] = REST_POSTURE[0] + 0.2  # a tight bound, for the test
    controls = np.zeros((2, 30, 6))
    controls[0, :, 0] = 1.0  # SF, the shoulder flexor, at full stimulation
    traj = batch.simulate(controls)
    assert traj.diverged.tolist() == [True, False]
    stop = int(np.argmax(traj.qpos[0, :, shoulder] > batch._bounds.high[shoulder]))
    np.testing.assert_array_equal(traj.qpos[0, stop:], np.broadcast_to(traj.qpos[0, stop], traj.qpos[0, stop:].shape))
