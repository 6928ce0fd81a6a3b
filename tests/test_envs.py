"""Conformance of every registered env, plus error handling and simulation health."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import myomorph
from myomorph.envs import make_env

ALL = myomorph.list_envs()


def test_registry_lists_every_task_and_morphology():
    assert "myomorph/ArmReachPrecise-muscle-v0" in ALL
    assert "myomorph/ArmReachFast-lowpass-slow-v0" in ALL
    for morph in ("muscle", "torque", "pd", "lowpass-fast", "lowpass-slow"):
        for task in ("ArmReachPrecise", "ArmReachFast"):
            assert f"myomorph/{task}-{morph}-v0" in gym.registry


@pytest.mark.parametrize("env_id", ALL)
def test_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def _trajectory(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(np.append(obs, r))
        if term or trunc:
            break
    return out


@pytest.mark.parametrize("env_id", ALL)
def test_same_seed_and_actions_give_identical_trajectories(env_id):
    env1, env2 = gym.make(env_id), gym.make(env_id)
    actions = [env1.action_space.sample() for _ in range(60)]
    t1, t2 = _trajectory(env1, 7, actions), _trajectory(env2, 7, actions)
    assert len(t1) == len(t2)
    for a, b in zip(t1, t2):
        np.testing.assert_array_equal(a, b)
    t3 = _trajectory(env1, 8, actions)
    assert not np.array_equal(t1[0], t3[0])  # another seed, another goal


@pytest.mark.parametrize("env_id", ALL)
def test_env_pickles_mid_episode(env_id):
    env = gym.make(env_id)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    lo, hi = env.action_space.low, env.action_space.high
    for _ in range(25):
        env.step(rng.uniform(lo, hi))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(25):
        a = rng.uniform(lo, hi)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
    np.testing.assert_array_equal(env.reset()[0], clone.reset()[0])  # the rng travelled too


# each task family's named reward terms (task-name prefix -> terms)
REWARD_TERMS = {
    "ArmReach": {"distance", "effort", "constant"},
    "ArmHillSmoothReach": {"angle", "velocity", "jerk"},
    "ArmHillBallHit": {"hit_speed", "miss_distance"},
    "FullBodySquat": {"angle", "velocity"},
    "FullBodyJump": {"height", "drift"},
    "BipedHop": {"velocity", "alive", "effort", "joint_limit"},
}
# tasks that report no hand/goal distance (the jump has no target)
NO_DISTANCE = ("FullBodyJump", "BipedHop")


@pytest.mark.parametrize("env_id", ALL)
def test_info_reports_named_terms_and_actuator_quantities(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(env.action_space.sample())
    task = env_id.split("/")[1].rsplit("-v", 1)[0]
    expected = [terms for prefix, terms in REWARD_TERMS.items() if task.startswith(prefix)]
    assert len(expected) == 1, f"add {task}'s reward terms to REWARD_TERMS"
    assert set(info["reward_terms"]) >= expected[0]
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert info["diverged"] is False
    assert task.startswith(NO_DISTANCE) or info["distance"] > 0
    act = info["actuator"]
    assert act["joint_torque"].shape == (len(env.unwrapped.body.joints),)
    dofs = [env.unwrapped.model.joint(j).dofadr[0] for j in env.unwrapped.body.joints]  # not the ball's
    np.testing.assert_allclose(act["joint_torque"], env.unwrapped.data.qfrc_actuator[dofs], atol=1e-9)
    if "muscle" in env_id:
        n_muscles = len(env.unwrapped.morphology.command_names())  # 4 on ArmMuJoCo, 6 on ArmHill, 20 on FullBody
        for key in ("activation", "length", "velocity", "force"):
            assert act[key].shape == (n_muscles,)
        layout = dict(env.unwrapped.obs_layout)
        obs = env.unwrapped._last_obs
        np.testing.assert_array_equal(obs[layout["muscle_force"]], act["force"])
        np.testing.assert_array_equal(obs[layout["muscle_activation"]], act["activation"])
    assert env.unwrapped.model is not None and env.unwrapped.data is not None


def test_hand_distance_matches_geometry():
    env = make_env("ArmReachPrecise", "torque")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(2))
    q = env.data.qpos
    hand = np.array([0.5 * np.cos(q[0]) + 0.5 * np.cos(q[0] + q[1]), 0.5 * np.sin(q[0]) + 0.5 * np.sin(q[0] + q[1]), 0])
    assert info["distance"] == pytest.approx(np.linalg.norm(hand - env.task.goal), abs=1e-12)


def test_reward_variants():
    paper = make_env("ArmReachPrecise", "torque")
    code = make_env("ArmReachPrecise", "torque", task_kwargs={"distance": "mse"})
    for env in (paper, code):
        env.reset(seed=0)
    _, r_paper, _, _, i_paper = paper.step(np.zeros(2))
    _, r_code, _, _, _ = code.step(np.zeros(2))
    d = i_paper["distance"]
    assert i_paper["reward_terms"]["distance"] == pytest.approx(-0.1 * (d + np.log(d + 1e-8)))
    assert r_code != pytest.approx(r_paper)


def test_fast_reaching_terminates_within_reach_and_pays_bonus():
    env = make_env("ArmReachFast", "torque", task_kwargs={"reach_bonus": 10.0})
    env.reset(seed=0)
    env.task.goal = env.data.site_xpos[env.task._hand].copy()  # put the goal at the hand
    _, reward, terminated, _, info = env.step(np.zeros(2))
    assert terminated and info["reached"] and info["reward_terms"]["reach_bonus"] == 10.0
    precise = make_env("ArmReachPrecise", "torque")
    precise.reset(seed=0)
    precise.task.goal = precise.data.site_xpos[precise.task._hand].copy()
    assert not precise.step(np.zeros(2))[2]


def test_episode_is_truncated_after_1000_steps():
    env = gym.make("myomorph/ArmReachPrecise-torque-v0")
    env.reset(seed=0)
    for _ in range(1000):
        _, _, term, trunc, _ = env.step(np.zeros(2))
    assert trunc and not term


def test_divergence_is_flagged_not_reset():
    env = make_env("ArmReachPrecise", "torque", morphology_kwargs={"tau_max": 1e14})
    env.reset(seed=0)
    for _ in range(50):
        obs, reward, terminated, truncated, info = env.step(np.ones(2))
        if info["diverged"]:
            break
    assert info["diverged"] and terminated and "MuJoCo warning" in info["divergence"]
    assert np.isfinite(reward) and np.isfinite(obs).all()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    assert not env.step(np.zeros(2))[4]["diverged"]


def test_divergence_in_python_stepped_morphology():
    env = make_env("ArmReachPrecise", "muscle", morphology_kwargs={"implementation": "reference", "f_max": 1e15})
    env.reset(seed=0)
    for _ in range(50):
        *_, terminated, _, info = env.step(np.array([1.0, 0.0, 1.0, 0.0]))
        if info["diverged"]:
            break
    assert info["diverged"] and terminated


@pytest.mark.parametrize("action, word", [(np.zeros(3), "shape"), (np.array([np.nan, 0.0]), "NaN")])
def test_bad_actions_are_named(action, word):
    env = make_env("ArmReachPrecise", "torque")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=word):
        env.step(action)


def test_actions_are_clipped_to_bounds():
    env = make_env("ArmReachPrecise", "muscle")
    env.reset(seed=0)
    env.step(np.array([5.0, -3.0, 0.5, 2.0]))
    np.testing.assert_array_equal(env.data.ctrl, [1.0, 0.0, 0.5, 1.0])


@pytest.mark.parametrize(
    "call, word",
    [
        (lambda: myomorph.make("myomorph/ArmReachNowhere-torque-v0"), "unknown env id"),
        (lambda: make_env("Juggling", "torque"), "unknown task"),
        (lambda: make_env("ArmReachPrecise", "hydraulic"), "no morphology"),
        (lambda: make_env("ArmReachPrecise", "torque", timestep=0.0), "timestep"),
        (lambda: make_env("ArmReachPrecise", "torque", timestep=-0.001), "timestep"),
        (lambda: make_env("ArmReachPrecise", "torque", frame_skip=0), "frame_skip"),
        (lambda: make_env("ArmReachPrecise", "torque", morphology_kwargs={"tau_max": -30}), "tau_max"),
        (lambda: make_env("ArmReachPrecise", "torque", task_kwargs={"variant": "slow"}), "variant"),
        (lambda: make_env("ArmReachPrecise", "torque", task_kwargs={"nonsense": 1}), "nonsense"),
    ],
)
def test_bad_configuration_is_named(call, word):
    with pytest.raises(ValueError, match=word):
        call()


def test_timestep_ablation_keeps_control_step():
    env = make_env("ArmReachPrecise", "muscle", timestep=0.001, frame_skip=10)
    assert env.dt == pytest.approx(0.01) and env.model.opt.timestep == pytest.approx(0.001)


def test_tau_max_60_is_selectable():
    env = make_env("ArmReachPrecise", "torque", morphology_kwargs={"tau_max": 60.0})
    env.reset(seed=0)
    info = env.step(np.array([1.0, -1.0]))[4]
    np.testing.assert_allclose(info["actuator"]["joint_torque"], [60.0, -60.0])
