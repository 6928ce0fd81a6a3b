"""The hopping task on the Biped: reward terms in closed form, termination, resets, observations."""

import math

import mujoco
import numpy as np
import pytest

from myomorph.envs.base import MorphologyEnv
from myomorph.models import biped
from myomorph.models.biped import RANGES, STANDING_PELVIS_HEIGHT
from myomorph.tasks.hopping import Hopping
from myomorph.tasks.hopping import _lowest_point

G = 9.81


def make(task=None, **kwargs):
    return MorphologyEnv(biped(), "torque", task or Hopping(**kwargs), morphology_kwargs={"tau_max": 600.0})


def qadr(env, name):
    return env.model.joint(name).qposadr[0]


def dofadr(env, name):
    return env.model.joint(name).dofadr[0]


def obs_term(env, obs, name):
    return obs[dict(env.obs_layout)[name]]


def test_observation_layout_and_sizes():
    env = make()
    names = [n for n, _ in env.obs_layout]
    assert names[-8:] == [
        "pelvis_height",
        "pelvis_angle",
        "root_velocity",
        "head_position",
        "torso_angle",
        "com_height",
        "com_velocity",
        "foot_contact",
    ]
    assert env.observation_space.shape == (7 + 7 + 21 + 13,)
    assert env.task.max_episode_steps == 1000


def test_upright_standing_is_not_terminated():
    """The standing pose (qpos0) passes every check; the paper's tibia limit of 0.3 m would not."""
    env = make(noise=0.0, settle_steps=0)
    env.reset(seed=0)
    assert env.task.fall(env.data) == ""
    assert env.data.site_xpos[env.model.site("tibia_r").id, 2] == pytest.approx(0.2975, abs=1e-3)
    strict = Hopping(tibia_min=0.3)
    strict.bind(env.model, env.body)
    assert strict.fall(env.data) == "tibia_r"


def test_a_held_standing_episode_runs_its_full_length():
    """Stiff joint feedback with the ankles at 0.08 rad (COM over mid-foot): 1000 steps, never
    terminated, reward 1 per step up to the tiny effort and velocity terms."""
    env = make(noise=0.0, settle_steps=0)
    env.reset(seed=0)
    qa = [qadr(env, j) for j in env.body.joints]
    va = [dofadr(env, j) for j in env.body.joints]
    target = np.array([0, 0, 0, 0.08, 0, 0, 0.08])
    total = 0.0
    for _ in range(1000):
        u = np.clip(-(3000 * (env.data.qpos[qa] - target) + 100 * env.data.qvel[va]) / 600, -1, 1)
        obs, reward, terminated, _, info = env.step(u)
        assert not terminated, info["fall"]
        total += reward
    assert total == pytest.approx(1000.0, abs=2.0)
    assert info["pelvis_height"] == pytest.approx(STANDING_PELVIS_HEIGHT, abs=0.01)
    assert obs_term(env, obs, "foot_contact") == pytest.approx([1.0, 1.0])
    # joint observations follow the state (the Biped's controlled joints are not contiguous in qpos)
    assert obs[:7] == pytest.approx(env.data.qpos[qa])
    assert obs[3] == pytest.approx(0.08, abs=0.01)


def test_standing_reset_draws_symmetric_joints_and_touches_the_floor():
    env = make(settle_steps=0)
    for seed in range(20):
        env.reset(seed=seed)
        data = env.data
        for joint in ("hip", "knee", "ankle"):
            lo, hi = RANGES[f"{joint}_r"]
            q = data.qpos[qadr(env, f"{joint}_r")]
            assert 0.3 * lo <= q <= 0.3 * hi
            assert data.qpos[qadr(env, f"{joint}_l")] == q
        assert data.qpos[qadr(env, "lumbar")] == 0.0
        assert np.all(data.qvel == 0.0)
        assert _lowest_point(env.model, data, env.task._body_geoms) == pytest.approx(0.0, abs=1e-12)
        eq = data.efc_pos[data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]
        assert np.abs(eq).max() < 1e-12  # knee slides on their polynomial
        assert env.task.fall(data) == ""
    draws = set()
    for seed in range(5):
        env.reset(seed=seed)
        draws.add(round(float(env.data.qpos[qadr(env, "hip_r")]), 9))
    assert len(draws) == 5


def test_reset_is_deterministic_per_seed():
    a, b = make(), make()
    oa, _ = a.reset(seed=7)
    ob, _ = b.reset(seed=7)
    assert np.array_equal(oa, ob)
    oc, _ = b.reset(seed=8)
    assert not np.array_equal(oa, oc)


def test_free_fall_start_falls_freely_during_settling():
    """Pelvis released at 1.5 m, 100 physics steps of zero control in the air: the COM velocity is
    exactly -g t (no contact, no external force), t = 0.2 s."""
    env = make(start="free_fall")
    obs, _ = env.reset(seed=3)
    t = 100 * env.model.opt.timestep
    assert obs_term(env, obs, "com_velocity")[1] == pytest.approx(-G * t, abs=1e-9)
    assert obs_term(env, obs, "com_velocity")[0] == pytest.approx(0.0, abs=1e-9)
    assert obs_term(env, obs, "foot_contact") == pytest.approx([0.0, 0.0])
    assert env.data.xpos[env.model.body("pelvis").id, 2] == pytest.approx(1.5 - 0.5 * G * t**2, abs=0.01)


def test_com_velocity_is_the_true_centre_of_mass_velocity(rng):
    """subtree_linvel of the root against a finite difference of subtree_com along qvel."""
    env = make()
    env.reset(seed=0)
    model, data = env.model, env.data
    data.qvel[:] = rng.normal(0, 1, model.nv)
    mujoco.mj_forward(model, data)
    v = env.task.com_velocity(model, data).copy()
    h = 1e-7
    plus = mujoco.MjData(model)
    plus.qpos[:] = data.qpos
    mujoco.mj_integratePos(model, plus.qpos, data.qvel, h)
    mujoco.mj_forward(model, plus)
    fd = (plus.subtree_com[1] - data.subtree_com[1]) / h
    assert v == pytest.approx(fd, abs=1e-5)


def _state(env, vz, near_limit=()):
    """Upright, pelvis rising at vz (every body translates with it, so v_COM = (0, 0, vz))."""
    env.reset(seed=0)
    data = env.data
    data.qpos[:] = env.model.qpos0
    data.qvel[:] = 0.0
    data.qvel[dofadr(env, "pelvis_ty")] = vz
    for name in near_limit:
        data.qpos[qadr(env, name)] = env.model.joint(name).range[1] - 0.05
    mujoco.mj_forward(env.model, data)


@pytest.mark.parametrize("vz, expected", [(0.5, math.exp(0.5) - 1), (12.0, math.exp(10.0) - 1), (-1.0, 0.0)])
def test_reward_terms_in_closed_form(vz, expected):
    env = make(noise=0.0, settle_steps=0)
    _state(env, vz, near_limit=("knee_r", "hip_l"))
    u = np.array([0.5, -0.5, 1.0, 0.0, 0.2, 0.0, -1.0])
    result = env.task.evaluate(env.model, env.data, u)
    assert result.terms["velocity"] == pytest.approx(expected, rel=1e-12)
    assert result.terms["alive"] == 1.0
    assert result.terms["effort"] == pytest.approx(-1e-4 * np.mean(u**2), rel=1e-12)
    assert result.terms["joint_limit"] == pytest.approx(-2e-3)
    assert result.reward == pytest.approx(sum(result.terms.values()))
    assert not result.terminated and result.info["com_velocity"] == pytest.approx(vz)


def test_difference_velocity_matches_the_com_rise_per_step():
    env = make(velocity="difference", noise=0.0, settle_steps=0)
    env.reset(seed=0)
    z0 = env.data.subtree_com[1, 2]
    _, _, _, _, info = env.step(np.zeros(7))
    dz = env.data.subtree_com[1, 2] - z0
    assert info["com_velocity"] == pytest.approx(dz / 0.01, rel=1e-9)
    assert info["reward_terms"]["velocity"] == pytest.approx(math.exp(max(0.0, min(10.0, 100 * dz))) - 1)
    state = env.task.get_state()
    env.task.set_state(state)
    assert np.array_equal(env.task.get_state(), state)


@pytest.mark.parametrize(
    "edit, reason",
    [
        ({"pelvis_ty": -0.8}, "pelvis"),
        ({"lumbar": -1.25}, "torso_forward"),
        ({"lumbar": 0.95}, "torso_backward"),
        ({"pelvis_tilt": -0.5, "lumbar": -0.8}, "torso_forward"),
        ({"pelvis_ty": -1.35}, "skull"),
    ],
)
def test_termination_conditions(edit, reason):
    env = make(noise=0.0, settle_steps=0)
    _state(env, 0.0)
    for name, value in edit.items():
        env.data.qpos[qadr(env, name)] = value
    mujoco.mj_forward(env.model, env.data)
    result = env.task.evaluate(env.model, env.data, np.zeros(7))
    assert result.terminated and result.info["fall"] == reason
    assert result.terms["alive"] == 0.0


def test_torso_angle_is_the_forward_pitch_of_the_torso_frame():
    env = make(noise=0.0, settle_steps=0)
    _state(env, 0.0)
    env.data.qpos[qadr(env, "lumbar")] = -0.3  # lumbar flexion leans forward
    env.data.qpos[qadr(env, "pelvis_tilt")] = -0.2  # and so does an anterior pelvis tilt
    mujoco.mj_forward(env.model, env.data)
    obs = env._observe()
    assert obs_term(env, obs, "torso_angle") == pytest.approx([0.5], abs=1e-12)
    assert obs_term(env, obs, "pelvis_angle") == pytest.approx([0.2], abs=1e-12)
    head = obs_term(env, obs, "head_position")
    assert head[0] > 0.1  # the head is ahead of the pelvis


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"start": "crouch"}, "start"),
        ({"velocity": "fd"}, "velocity"),
        ({"noise": 2.0}, "noise"),
        ({"settle_steps": -1}, "settle_steps"),
        ({"torso_limits": (0.1, 1.0)}, "torso_limits"),
        ({"v_clip": 0.0}, "v_clip"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
    ],
)
def test_bad_arguments_are_named(kwargs, word):
    with pytest.raises(ValueError, match=word):
        Hopping(**kwargs)


def test_render_uses_the_tracking_camera():
    env = MorphologyEnv(biped(), "torque", Hopping(), morphology_kwargs={"tau_max": 600.0}, render_mode="rgb_array")
    env.reset(seed=0)
    assert env._camera_names() == ["track"]
    try:
        frame = env.render()
    except Exception as error:  # no OpenGL here (set MUJOCO_GL=egl or osmesa)
        pytest.skip(f"no rendering: {error}")
    finally:
        env.close()
    assert frame.shape == (480, 640, 3) and frame.std() > 0


@pytest.mark.parametrize("start", ["standing", "free_fall"])
def test_conformance_determinism_and_pickling(start):
    import pickle

    from gymnasium.utils.env_checker import check_env

    env = make(start=start, velocity="difference")
    check_env(env, skip_render_check=True)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(40, 7))
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=5)
        out = [obs]
        for a in actions[:20]:
            obs, reward, terminated, _, _ = env.step(a)
            out.append(np.append(obs, reward))
            if terminated:
                break
        runs.append(np.concatenate(out))
    assert np.array_equal(runs[0], runs[1])
    clone = pickle.loads(pickle.dumps(env))
    for a in actions[20:25]:
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        assert np.array_equal(o1, o2) and r1 == r2


def test_hopping_needs_a_planar_root_and_the_termination_sites():
    from myomorph.models import arm_mujoco

    with pytest.raises(ValueError, match="skull"):
        MorphologyEnv(arm_mujoco(), "torque", Hopping(), morphology_kwargs={"tau_max": 30.0})
    with pytest.raises(ValueError, match="planar root"):
        MorphologyEnv(biped(), "torque", Hopping(root_body="torso"), morphology_kwargs={"tau_max": 600.0})
