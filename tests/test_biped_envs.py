"""The registered Biped hopping envs: action layout, actuator parameters, episode length, presets,
the zero-control muscle Biped, and the PD gains' step response."""

import gymnasium as gym
import numpy as np
import pytest

import myomorph  # noqa: F401  (registers the envs)
from myomorph.envs import agent_preset
from myomorph.envs.domains import biped as domain
from myomorph.rl.config import MPOConfig
from myomorph.studies.biped_pd import step_response

MORPHS = ("muscle", "torque", "pd", "lowpass-fast", "lowpass-slow")


@pytest.mark.parametrize("morph", MORPHS)
def test_registered_with_1000_step_episodes_and_the_independent_action(morph):
    env = gym.make(f"myomorph/BipedHop-{morph}-v0")
    assert env.spec.max_episode_steps == 1000
    assert env.action_space.shape == ((8,) if morph == "muscle" else (4,))
    inner = env.unwrapped
    env.reset(seed=3)
    action = env.action_space.sample()
    env.step(action)
    names = [inner.model.actuator(i).name for i in range(inner.model.nu)]
    ctrl = dict(zip(names, inner.data.ctrl))
    # the independent part is lumbar + right leg, in that order; the left leg copies the right
    right = [n for n in names if not n.startswith(("hip_l", "knee_l", "ankle_l"))]
    assert right[0].startswith("lumbar") and all("_r_" in n for n in right if not n.startswith("lumbar"))
    np.testing.assert_array_equal([ctrl[n] for n in right], action)
    for n in names:
        if n.split("_")[0] in ("hip", "knee", "ankle") and n.split("_")[1] == "l":
            assert ctrl[n] == ctrl[n.replace("_l_", "_r_", 1)]


def test_muscle_and_torque_parameters_are_the_released_ones():
    muscle = gym.make("myomorph/BipedHop-muscle-v0").unwrapped
    gear = muscle.model.actuator_gear[:, 0]
    np.testing.assert_allclose(gear[0::2], 0.095829, atol=5e-7)
    np.testing.assert_allclose(gear[1::2], -0.095890, atol=5e-7)
    np.testing.assert_array_equal(muscle.model.actuator_gainprm[:, 2], 5000.0)  # F_max
    np.testing.assert_array_equal(muscle.model.actuator_gainprm[:, 6], 1.0)  # vmax
    assert not muscle.model.actuator_actearly.any()
    torque = gym.make("myomorph/BipedHop-torque-v0").unwrapped
    np.testing.assert_array_equal(torque.model.actuator_gear[:, 0], 600.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_zero_control_muscle_biped_settles_without_divergence(seed):
    """Zero stimulation: the body folds (the hopping task ends the episode within 0.5 s) and,
    stepped on past that for 4 s, comes to rest on the floor without diverging."""
    env = gym.make("myomorph/BipedHop-muscle-v0").unwrapped
    env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape)
    ended = False
    for _ in range(400):
        _, _, term, _, info = env.step(zero)
        assert not info["diverged"]
        ended |= term
    data = env.data
    assert ended  # unstimulated muscles do not hold the body up
    assert np.isfinite(data.qpos).all() and np.abs(data.qvel).max() < 0.1
    assert data.act.max() < 1e-6


@pytest.mark.parametrize("preset", ["released-code", "paper-table"])
def test_agent_presets_are_valid_mpo_configs(preset):
    for morph in MORPHS:
        cfg = MPOConfig.from_dict(agent_preset("BipedHop", morph, preset))
        assert (cfg.lr_actor, cfg.lr_critic, cfg.lr_dual) == (3e-4, 3e-4, 1e-2)
        assert cfg.batch_size == 256 and cfg.return_normalizer and cfg.n_step == 3
        assert cfg.clip_actor == cfg.clip_critic == 0.0
    cfg = MPOConfig.from_dict(agent_preset("BipedHop", "muscle", preset))
    schedule = (cfg.steps_between_batches, cfg.batch_iterations)
    assert schedule == ((1000, 30) if preset == "released-code" else (50, 50))


def test_perturbation_preset_has_table_4s_rates():
    m = agent_preset("BipedHop", "muscle", "perturbation")
    t = agent_preset("BipedHop", "torque", "perturbation")
    assert (m["steps_between_batches"], m["batch_iterations"], m["batch_size"]) == (1000, 30, 256)
    assert (m["lr_actor"], m["lr_critic"], m["lr_dual"], m["clip_actor"], m["clip_critic"]) == (
        9e-4,
        3e-3,
        1e-2,
        1e-5,
        3e-7,
    )
    assert (t["lr_actor"], t["lr_critic"], t["lr_dual"], t["clip_actor"], t["clip_critic"]) == (
        1e-3,
        7e-4,
        2e-2,
        2e-5,
        1e-6,
    )


@pytest.mark.parametrize(
    "joint, step, rise", [("lumbar", 0.3, 0.19), ("hip_r", 0.3, 0.15), ("knee_r", -0.3, 0.14), ("ankle_r", 0.3, 0.12)]
)
def test_pd_gains_track_a_step_as_documented(joint, step, rise):
    r = step_response(joint, step)
    assert r["rise_90_s"] <= rise + 1e-9
    assert r["overshoot"] <= 0.05
    assert abs(r["final_error_rad"]) < 0.015
    assert r["peak_torque"] <= domain.TAU_MAX + 1e-9


def test_pd_step_response_detects_weak_gains():
    weak = step_response("hip_r", 0.3, kp=[100.0] * 7, kd=[10.0] * 7)
    assert not weak["rise_90_s"] <= 0.15 or abs(weak["final_error_rad"]) > 0.015
