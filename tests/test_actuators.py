"""Torque, PD and low-pass morphologies against their closed forms."""

import numpy as np
import pytest

from myomorph.envs import make_env


def _still(env):
    env.reset(seed=0)
    env.data.qvel[:] = 0
    env._forward()


def test_torque_is_tau_max_times_u():
    env = make_env("ArmReachPrecise", "torque", morphology_kwargs={"tau_max": [30.0, 20.0]})
    _still(env)
    info = env.step(np.array([0.5, -0.25]))[4]
    np.testing.assert_allclose(info["actuator"]["joint_torque"], [15.0, -5.0], atol=1e-12)


@pytest.mark.parametrize("name, tau", [("lowpass-fast", 0.01), ("lowpass-slow", 1.0)])
def test_lowpass_follows_discrete_filter_and_has_its_time_constant(name, tau):
    env = make_env("ArmReachPrecise", name)
    _still(env)
    dt = env.model.opt.timestep
    n_steps = int(round(3 * tau / env.dt)) if tau > 0.05 else 10
    torques = []
    for k in range(1, n_steps + 1):
        info = env.step(np.array([1.0, 1.0]))[4]
        torques.append(info["actuator"]["joint_torque"][1])
        a = 1 - (1 - dt / tau) ** (env.frame_skip * k)
        assert info["actuator"]["joint_torque"][1] == pytest.approx(30.0 * a, abs=1e-9)
    if tau >= 0.1:  # resolvable at the control step: 63.2 % of the step after one time constant
        t = env.dt * np.arange(1, n_steps + 1)
        t63 = np.interp(0.632 * 30.0, torques, t)
        assert t63 == pytest.approx(tau, rel=0.01)


def test_pd_tracks_a_step_without_oscillation():
    env = make_env("ArmReachPrecise", "pd", task_kwargs={"qvel_noise": 0.0})
    env.model.opt.gravity[:] = 0.0  # the gains do not compensate gravity; test tracking alone
    for joint in (0, 1):
        env.reset(seed=0)
        target = 0.8
        action = np.zeros(2)
        action[joint] = target / 2.0944
        np.testing.assert_allclose(env.morphology.target_angle(env.model, action)[joint], target, rtol=1e-4)
        q = np.array([env.step(action)[0][joint] for _ in range(200)])
        assert abs(q[-1] - target) < 0.01 * target  # tracked within 1 %
        assert q.max() < target * 1.02  # no more than 2 % overshoot
        assert np.all(np.abs(np.diff(q[q.argmax() :])) < 1e-2)  # no ringing after the peak


def test_pd_with_gravity_leaves_a_gravity_offset():
    env = make_env("ArmReachPrecise", "pd", task_kwargs={"qvel_noise": 0.0})
    env.reset(seed=0)
    action = np.array([0.5 / 2.0944, 0.0])
    for _ in range(300):
        obs, *_ = env.step(action)
    shoulder = obs[0]
    g_torque = abs(env.data.qfrc_bias[0])  # gravity torque held by the PD
    assert shoulder == pytest.approx(0.5 - g_torque / 150.0, abs=5e-3)


def test_pd_clips_at_tau_max():
    env = make_env("ArmReachPrecise", "pd")
    _still(env)
    info = env.step(np.array([1.0, -1.0]))[4]
    np.testing.assert_allclose(np.abs(info["actuator"]["joint_torque"]), [30.0, 30.0])


def test_pd_gains_applies_the_gains_it_is_given():
    from myomorph.envs.base import MorphologyEnv
    from myomorph.models import arm_mujoco
    from myomorph.tasks import Reaching

    env = MorphologyEnv(
        arm_mujoco(), "pd-gains", Reaching(qvel_noise=0.0), morphology_kwargs={"target": [0.5, -0.2], "tau_max": 30.0}
    )
    env.reset(seed=0)
    env.data.qpos[:] = [0.1, 0.3]
    env.data.qvel[:] = [0.5, -1.0]
    env._forward()
    kp, kd = np.array([20.0, 40.0]), np.array([3.0, 5.0])
    env.morphology.apply_action(env.model, env.data, np.concatenate([kp / 300.0, kd / 50.0]))
    import mujoco

    mujoco.mj_forward(env.model, env.data)
    expected = kp * (np.array([0.5, -0.2]) - env.data.qpos) - kd * env.data.qvel
    np.testing.assert_allclose(env.data.qfrc_actuator, np.clip(expected, -30, 30), atol=1e-12)
    env.morphology.apply_action(env.model, env.data, np.array([1.0, 1.0, 0.0, 0.0]))
    mujoco.mj_forward(env.model, env.data)
    np.testing.assert_allclose(np.abs(env.data.qfrc_actuator), [30.0, 30.0])  # the joint limit


def test_pd_gains_ranges_per_joint():
    from myomorph.envs.base import MorphologyEnv
    from myomorph.models import arm_mujoco
    from myomorph.tasks import Reaching

    kwargs = {"target": [0.5, -0.2], "tau_max": 1e3, "kp_max": [100.0, 400.0], "kd_max": [10.0, 20.0]}
    env = MorphologyEnv(arm_mujoco(), "pd-gains", Reaching(qvel_noise=0.0), morphology_kwargs=kwargs)
    env.reset(seed=0)
    env.data.qpos[:] = [0.1, 0.3]
    env.data.qvel[:] = [0.5, -1.0]
    action = np.array([0.25, 0.5, 0.1, 1.0])
    env.morphology.apply_action(env.model, env.data, action)
    import mujoco

    mujoco.mj_forward(env.model, env.data)
    kp, kd = action[:2] * [100.0, 400.0], action[2:] * [10.0, 20.0]
    expected = kp * (np.array([0.5, -0.2]) - env.data.qpos) - kd * env.data.qvel
    np.testing.assert_allclose(env.data.qfrc_actuator, expected, atol=1e-12)
    with pytest.raises(ValueError, match="kd_max"):
        MorphologyEnv(arm_mujoco(), "pd-gains", Reaching(), morphology_kwargs={"kd_max": [10.0, -1.0], "tau_max": 30.0})
