"""Smooth point-reaching and ball-serve tasks: closed forms, env steps against trajectory costs."""

import math

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from myomorph.envs import MorphologyEnv
from myomorph.health import disable_autoreset
from myomorph.models import arm_hill
from myomorph.models.arm_hill import state_samples
from myomorph.tasks import BallHit, SmoothReach, ball_hit_cost, smooth_reach_cost

DT = 0.01
G = np.array([9.81, 0.0, 0.0])


def _env(task, morphology="torque", **kw):
    return MorphologyEnv(arm_hill(), morphology, task, morphology_kwargs={"tau_max": 30.0}, **kw)


def _record(env, actions, seed=0):
    """Step the env through actions; the per-step observations, rewards and infos."""
    obs0, _ = env.reset(seed=seed)
    obs, rewards, infos = [], [], []
    for a in actions:
        o, r, term, trunc, info = env.step(a)
        assert not term and not info["diverged"]
        obs.append(o)
        rewards.append(r)
        infos.append(info)
    return obs0, np.array(obs), np.array(rewards), infos


def _initial_state(env):
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s0 = np.empty(mujoco.mj_stateSize(env.model, spec))
    mujoco.mj_getState(env.model, env.data, s0, spec)
    return s0


# --- smooth point-reaching ---------------------------------------------------------------------


def test_smooth_reach_cost_by_hand():
    q = np.array([[0.1, 0.2], [0.3, 0.5], [0.6, 0.9]])
    dq = np.array([[1.0, 2.0], [3.0, 1.0], [2.0, 0.5]])
    dq0 = np.array([0.5, -0.5])
    des = math.pi / 2
    cost, terms = smooth_reach_cost(q, dq, DT, dq0, w_jerk=1.0)
    angle = sum(2 / 2.45 * (q[k, j] - des) ** 2 for k in range(3) for j in range(2))
    velocity = sum(dq[k, j] ** 2 / s for k in range(3) for j, s in enumerate((18.7, 27.9)))
    hist = np.vstack([dq0, dq0, dq])  # dq_{-1} = dq_0, dq_0, dq_1..3
    jerk = sum(((hist[k + 2] - 2 * hist[k + 1] + hist[k]) / DT**2) ** 2 for k in range(3)).sum()
    assert terms["angle"] == pytest.approx(angle, rel=1e-12)
    assert terms["velocity"] == pytest.approx(velocity, rel=1e-12)
    assert terms["jerk"] == pytest.approx(jerk, rel=1e-12)
    assert cost == pytest.approx(angle + velocity + jerk, rel=1e-12)
    # the default jerk weight scales only the jerk term; per_step sums to the totals
    c6, t6 = smooth_reach_cost(q, dq, DT, dq0, per_step=True)
    assert t6["jerk"].shape == (3,) and t6["jerk"].sum() == pytest.approx(1e-6 * jerk, rel=1e-12)
    assert c6.sum() == pytest.approx(angle + velocity + 1e-6 * jerk, rel=1e-12)


def test_smooth_reach_cost_batches_and_divergence():
    rng = np.random.default_rng(0)
    q, dq = rng.normal(size=(4, 5, 6, 2)), rng.normal(size=(4, 5, 6, 2))
    cost, terms = smooth_reach_cost(q, dq, DT)
    assert cost.shape == (4, 5) and all(v.shape == (4, 5) for v in terms.values())
    single, _ = smooth_reach_cost(q[2, 3], dq[2, 3], DT)
    assert single == pytest.approx(cost[2, 3], rel=1e-12)
    q[1, 2, 3, 0] = np.nan
    cost, terms = smooth_reach_cost(q, dq, DT, divergence_cost=1e9)
    assert np.isfinite(cost).all() and cost[1, 2] == 1e9 and terms["divergence"][1, 2] == 1e9
    assert terms["angle"][1, 2] == 0 and terms["divergence"][0, 0] == 0
    with pytest.raises(ValueError, match="dt"):
        smooth_reach_cost(q, dq, 0.0)


def test_smooth_reach_env_costs_sum_to_the_trajectory_cost():
    task = SmoothReach()
    env = _env(task)
    assert env.dt == pytest.approx(DT) and env.model.nq == 2  # the reach scene has no ball
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, size=(90, 2))
    obs0, obs, rewards, infos = _record(env, actions, seed=5)
    q, dq, dq0 = obs[:, 0:2], obs[:, 2:4], obs0[2:4]
    assert np.any(dq0 != 0)  # the initial velocity noise enters the first jerk samples
    cost, terms = task.trajectory_cost(q, dq, DT, dq0)
    assert -rewards.sum() == pytest.approx(cost, rel=1e-9)
    _, per_step = task.trajectory_cost(q, dq, DT, dq0, per_step=True)
    for name in ("angle", "velocity", "jerk"):
        got = np.array([i["cost_terms"][name] for i in infos])
        np.testing.assert_allclose(got, per_step[name], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose([i["reward_terms"][name] for i in infos], -got)


def test_smooth_reach_rollout_gives_the_env_cost():
    task = SmoothReach(qvel_noise=0.0)
    env = _env(task)
    rng = np.random.default_rng(4)
    u = rng.uniform(-1, 1, size=(6, 90, 2))
    env.reset(seed=0)
    model = env.model
    disable_autoreset(model)
    state, _ = rollout.rollout(model, mujoco.MjData(model), _initial_state(env)[None], np.repeat(u, 10, axis=1))
    smp = state_samples(model, state, 10)
    cost, _ = task.trajectory_cost(smp["q"], smp["dq"], DT)
    for b in (0, 5):
        _, _, rewards, _ = _record(env, u[b])
        assert -rewards.sum() == pytest.approx(cost[b], rel=1e-9)


def _min_jerk_torque(model, c):
    """Inverse-dynamics torque of a minimum-jerk 0 -> 90/90 deg movement in 0.9 s, held over c s."""

    def s(t):
        x = min(max(t / 0.9, 0.0), 1.0)
        return 10 * x**3 - 15 * x**4 + 6 * x**5

    data, h = mujoco.MjData(model), 1e-4
    n = int(round(c / DT))
    out = []
    for k in range(0, 90, n):
        t = (k + n / 2) * DT
        data.qpos[:2] = math.pi / 2 * s(t)
        data.qvel[:2] = math.pi / 2 * (s(t + h) - s(t - h)) / (2 * h)
        data.qacc[:2] = math.pi / 2 * (s(t + h) - 2 * s(t) + s(t - h)) / h**2
        mujoco.mj_inverse(model, data)
        out += [data.qfrc_inverse[:2] / 30.0] * n
    return np.array(out[:90])


def test_default_jerk_weight_keeps_reaching_worth_it_and_the_literal_does_not():
    """The module docstring's table (measured from the hanging arm, q = 0): with w_jerk = 1e-6 a
    c = 0.3 s torque reach beats hanging still; with the literal w_jerk = 1 not moving is best."""
    task = SmoothReach(qvel_noise=0.0, initial_angles=(0.0, 0.0))
    env = _env(task)
    still = _record(env, np.zeros((90, 2)))
    reach = _record(env, _min_jerk_torque(env.model, 0.3))
    assert np.degrees(reach[1][-1, :2]) == pytest.approx([90, 90], abs=40)  # it got there (roughly)
    costs = {}
    for name, (_, obs, _, _) in (("still", still), ("reach", reach)):
        for w in (1e-6, 1.0):
            costs[name, w] = float(smooth_reach_cost(obs[:, :2], obs[:, 2:4], DT, w_jerk=w)[0])
    assert costs["still", 1e-6] == pytest.approx(90 * 2 * 2 / 2.45 * (math.pi / 2) ** 2, rel=1e-6)
    assert costs["reach", 1e-6] < 0.7 * costs["still", 1e-6]
    assert costs["reach", 1.0] > 1e4 * costs["still", 1.0]


# --- ball serve ----------------------------------------------------------------------------------


def _free_fall(t):
    return t[:, None] * G


def test_ball_hit_cost_synthetic():
    t = DT * np.arange(1, 11)
    v = _free_fall(t)
    cost, terms = ball_hit_cost(v, t)
    assert cost == 0 and terms["hit_speed"] == 0  # free fall is no hit
    hit = v.copy()
    hit[4:] += [3.0, 0.5, 0.0]  # hit at sample 4: +3 m/s downward, then free fall
    cost, terms = ball_hit_cost(hit, t)
    assert cost == pytest.approx(-hit[-1, 0])  # the largest downward speed comes last
    cost_w, _ = ball_hit_cost(hit, t, window=0.02)  # samples 4, 5, 6
    assert cost_w == pytest.approx(-hit[6, 0])
    up = v.copy()
    up[4:] -= [20.0, 0, 0]  # knocked upward: no downward speed after the hit
    assert ball_hit_cost(up, t)[0] == 0.0
    # batches, per-step increments and divergence
    batch = np.stack([v, hit, up])
    cost, terms = ball_hit_cost(batch, t)
    np.testing.assert_allclose(cost, [0.0, -hit[-1, 0], 0.0])
    inc_cost, inc = ball_hit_cost(batch, t, per_step=True)
    np.testing.assert_allclose(inc_cost.sum(-1), cost)
    batch[2, 3, 1] = np.inf
    cost, terms = ball_hit_cost(batch, t, divergence_cost=1e6)
    assert cost[2] == 1e6 and np.isfinite(cost).all()


def test_ball_hit_miss_shaping():
    t = DT * np.arange(1, 6)
    v = _free_fall(t)
    ball = np.array([[-1.0, 0.4, 0]] * 5)
    hand = np.array([[0.0, 0.4, 0]] * 5)
    hand[2, 0] = -0.6  # 0.4 m centre distance, 0.31 m surface gap at its closest
    cost, terms = ball_hit_cost(v, t, miss_weight=2.0, hand_pos=hand, ball_pos=ball)
    assert cost == pytest.approx(2.0 * (0.4 - 0.09)) and terms["miss_distance"] == cost
    with pytest.raises(ValueError, match="hand_pos"):
        ball_hit_cost(v, t, miss_weight=1.0)


def _swing(n_steps=70):
    """Raise the arm into the ball's path, then pull back (hits the ball at about 0.36 s)."""
    return np.array([[0.4, 0.2] if k < 35 else [-1.0, 0.0] for k in range(n_steps)])


@pytest.mark.parametrize("kwargs", [{}, {"window": 0.05}, {"miss_weight": 1.0}])
def test_ball_hit_env_costs_sum_to_the_trajectory_cost(kwargs):
    task = BallHit(**kwargs)
    env = _env(task)
    for actions in (_swing(), np.zeros((70, 2))):
        obs0, obs, rewards, infos = _record(env, actions, seed=2)
        layout = dict(env.obs_layout)
        t = DT * np.arange(1, 71)
        cost, terms = task.trajectory_cost(
            obs[:, layout["ball_velocity"]],
            t,
            model=env.model,
            hand_pos=obs[:, layout["hand_position"]],
            ball_pos=obs[:, layout["ball_position"]],
        )
        assert -rewards.sum() == pytest.approx(cost, rel=1e-12, abs=1e-12)
        for name in ("hit_speed", "miss_distance"):
            assert sum(i["cost_terms"][name] for i in infos) == pytest.approx(terms[name], abs=1e-12)
        if actions.any():
            assert infos[-1]["hit"] and cost < 0
            assert infos[-1]["hit_speed"] == pytest.approx(-cost)
        else:
            assert not infos[-1]["hit"]
            # a miss: the ball passes the hanging hand 0.4 m to its side (0.31 m surface gap)
            assert cost == (0.0 if not kwargs.get("miss_weight") else pytest.approx(0.4 - 0.09, abs=0.01))


def test_ball_hit_rollout_gives_the_env_cost():
    task = BallHit(qvel_noise=0.0)
    env = _env(task)
    env.reset(seed=0)
    model = env.model
    disable_autoreset(model)
    rng = np.random.default_rng(1)
    u = np.stack([_swing(), np.zeros((70, 2)), rng.uniform(-1, 1, size=(70, 2))])
    state, _ = rollout.rollout(model, mujoco.MjData(model), _initial_state(env)[None], np.repeat(u, 10, axis=1))
    smp = state_samples(model, state, 10)
    cost, _ = task.trajectory_cost(smp["ball_vel"], smp["time"], model=model)
    assert cost[0] < -1.0 and cost[1] == 0.0
    for b in range(3):
        _, _, rewards, _ = _record(env, u[b])
        assert -rewards.sum() == pytest.approx(cost[b], rel=1e-12, abs=1e-12)


def test_ball_hit_info_and_observation():
    env = _env(BallHit())
    obs, _ = env.reset(seed=0)
    layout = dict(env.obs_layout)
    np.testing.assert_allclose(obs[layout["ball_position"]], [-1.0, 0.4, 0.0])
    np.testing.assert_array_equal(obs[layout["ball_velocity"]], 0.0)
    _, r, _, _, info = env.step(np.zeros(2))
    assert r == 0.0 and not info["hit"] and info["distance"] > 1.0
    assert info["ball_speed_down"] == pytest.approx(9.81 * DT)


@pytest.mark.parametrize(
    "cls, kwargs, word",
    [
        (SmoothReach, {"s_theta": 0.0}, "s_theta"),
        (SmoothReach, {"w_jerk": -1.0}, "w_jerk"),
        (BallHit, {"hit_tol": 0.0}, "hit_tol"),
        (BallHit, {"window": -0.1}, "window"),
        (BallHit, {"ball_start": (0, 0)}, "ball_start"),
    ],
)
def test_bad_task_parameters_are_named(cls, kwargs, word):
    with pytest.raises(ValueError, match=word):
        cls(**kwargs)
