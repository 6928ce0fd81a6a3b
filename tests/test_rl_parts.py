"""Unit tests of the MPO pieces: replay, normalisers, networks, updaters, env layout."""

import gymnasium as gym
import numpy as np
import pytest
import torch

from myomorph.rl.agent import MPOAgent
from myomorph.rl.config import MPOConfig
from myomorph.rl.envs import ActionRescaler, EnvGroup, GroupSyncVectorEnv, flatten_packet, make_vector_env
from myomorph.rl.networks import Actor, ActorCritic, Critic
from myomorph.rl.normalizers import MeanStd, ReturnNormalizer
from myomorph.rl.replay import NStepReplay
from myomorph.rl.updaters import MPOActorUpdater, e_step, gaussian_kl, gaussian_log_prob

torch.set_num_threads(1)
SMALL = dict(actor_sizes=[16, 16], critic_sizes=[16, 16], parallel=1, sequential=1)


# ------------------------------------------------------------------------------ replay
def _fill(replay, rewards, ends, extra=0.0):
    """Stores a sequence for 1 env; obs = t, next_obs = 100 + t, reward = rewards[t]."""
    for t, (r, end) in enumerate(zip(rewards, ends)):
        replay.store(
            np.array([[t]], np.float32),
            np.array([[0.0]], np.float32),
            np.array([[100 + t]], np.float32),
            np.array([r + extra], np.float32),
            np.array([end == "term"]),
            np.array([end == "trunc"]),
        )


def test_nstep_returns_match_hand_computation():
    replay = NStepReplay(100, 1, 1, 1, n_step=3, discount=0.5, rng=np.random.default_rng(0))
    _fill(replay, [1, 2, 3, 4, 5, 6, 7], [None, None, None, "term", None, "trunc", None])
    g = 0.5
    expected = [  # (return, discount product, next_obs)
        (1 + g * 2 + g * g * 3, g**3, 102),  # full 3-step return
        (2 + g * 3 + g * g * 4, 0.0, 103),  # reaches the termination: no bootstrap
        (3 + g * 4, 0.0, 103),  # cut at the termination
        (4, 0.0, 103),  # the terminal step itself
        (5 + g * 6, g**2, 105),  # truncation: bootstraps from final obs
        (6, g, 105),  # the truncated step itself
        (7, g, 106),  # newest row: 1 step so far
    ]
    for row, (ret, disc, nxt) in enumerate(expected):
        assert replay.rewards[row, 0] == pytest.approx(ret)
        assert replay.discounts[row, 0] == pytest.approx(disc)
        assert replay.next_obs[row, 0, 0] == nxt
    assert replay.obs[:7, 0, 0].tolist() == list(range(7))


def test_nstep_columns_are_independent_and_ring_wraps():
    replay = NStepReplay(8, 2, 1, 1, n_step=2, discount=0.9, rng=np.random.default_rng(0))
    for t in range(6):  # env 0 terminates at t=1, env 1 never
        replay.store(
            np.full((2, 1), t, np.float32),
            np.zeros((2, 1), np.float32),
            np.full((2, 1), 100 + t, np.float32),
            np.array([1.0, 10.0], np.float32),
            np.array([t == 1, False]),
            np.array([False, False]),
        )
    assert replay.rows == 4 and replay.size == 4 and len(replay) == 8
    # Row of t=4 (index 0 after wrapping): both envs have 2-step returns.
    assert replay.obs[0, :, 0].tolist() == [4, 4]
    assert replay.rewards[0].tolist() == pytest.approx([1.9, 19.0])
    assert replay.next_obs[0, :, 0].tolist() == [105, 105]


def _reference_store(replay, obs, actions, next_obs, rewards, terminated, truncated):
    """``NStepReplay.store`` as written before its whole-row fast path (index arrays always)."""
    terminated = np.asarray(terminated, bool)
    rewards = np.asarray(rewards, np.float32)
    discounts = np.where(terminated, np.float32(0), replay.discount).astype(np.float32)
    i = replay.index
    replay.obs[i], replay.actions[i], replay.next_obs[i] = obs, actions, next_obs
    replay.rewards[i], replay.discounts[i] = rewards, discounts
    replay.resets[i] = terminated | np.asarray(truncated, bool)
    extend = np.ones(replay.num_envs, bool)
    for back in range(1, min(replay.size, replay.n_step - 1) + 1):
        row = (i - back) % replay.rows
        extend &= ~replay.resets[row]
        if not extend.any():
            break
        cols = np.flatnonzero(extend)
        replay.rewards[row, cols] += replay.discounts[row, cols] * rewards[cols]
        replay.discounts[row, cols] *= discounts[cols]
        replay.next_obs[row, cols] = next_obs[cols]
    replay.index = (i + 1) % replay.rows
    replay.size = min(replay.size + 1, replay.rows)


@pytest.mark.parametrize("end_probability", [0.0, 0.02, 0.3])
def test_nstep_store_equals_reference_bit_for_bit(end_probability):
    rng = np.random.default_rng(3)
    fast = NStepReplay(60, 4, 3, 2, 4, 0.97, np.random.default_rng(0))
    ref = NStepReplay(60, 4, 3, 2, 4, 0.97, np.random.default_rng(0))
    for _ in range(40):  # wraps the 15-row ring
        step = (
            rng.normal(size=(4, 3)).astype(np.float32),
            rng.normal(size=(4, 2)).astype(np.float32),
            rng.normal(size=(4, 3)).astype(np.float32),
            rng.normal(size=4),
            rng.random(4) < end_probability,
            rng.random(4) < end_probability,
        )
        fast.store(*step)
        _reference_store(ref, *step)
    for key in NStepReplay._ARRAYS:
        assert np.array_equal(getattr(fast, key), getattr(ref, key)), key


def test_mark_boundary_stops_accumulation():
    replay = NStepReplay(10, 1, 1, 1, n_step=3, discount=0.5, rng=np.random.default_rng(0))
    _fill(replay, [1, 2], [None, None])
    replay.mark_boundary()
    _fill(replay, [4], [None])
    assert replay.rewards[0, 0] == pytest.approx(1 + 0.5 * 2)
    assert replay.rewards[1, 0] == pytest.approx(2) and replay.discounts[1, 0] == 0.5


def test_replay_state_roundtrip_continues_sampling():
    replay = NStepReplay(50, 2, 3, 1, 3, 0.9, np.random.default_rng(1))
    rng = np.random.default_rng(2)
    for _ in range(7):
        replay.store(
            rng.normal(size=(2, 3)),
            rng.normal(size=(2, 1)),
            rng.normal(size=(2, 3)),
            rng.normal(size=2),
            np.array([False, True]),
            np.array([False, False]),
        )
    state = replay.state_dict()
    copy = NStepReplay(50, 2, 3, 1, 3, 0.9, np.random.default_rng(99))
    copy.load_state_dict(state)
    a, b = replay.sample(16), copy.sample(16)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


# -------------------------------------------------------------------------- normalisers
def test_mean_std_matches_numpy():
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, [0.5, 2.0, 10.0], size=(1000, 3))
    norm = MeanStd((3,))
    np.testing.assert_array_equal(norm.std, np.ones(3))  # identity before any update
    for chunk in np.array_split(data[:600], 7):
        norm.record(chunk)
    norm.update()
    norm.record(data[600:])
    np.testing.assert_allclose(norm.mean, data[:600].mean(0), rtol=1e-12)  # not yet folded
    norm.update()
    np.testing.assert_allclose(norm.mean, data.mean(0), rtol=1e-12)
    np.testing.assert_allclose(norm.std, data.std(0), rtol=1e-12)
    x = torch.as_tensor(data[:5], dtype=torch.float32)
    expected = (data[:5] - data.mean(0)) / data.std(0)
    np.testing.assert_allclose(norm(x).numpy(), expected, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("rows", [1, 10, 257])
def test_mean_std_record_is_bit_identical_to_numpy_mean_and_var(rows):
    """``record`` merges numpy's own batch mean and var (ddof 0) times the count, bit for bit."""
    from myomorph.rl.normalizers import _merge

    rng = np.random.default_rng(rows)
    norm = MeanStd((26,))
    count, mean, m2 = 0, np.zeros(26), np.zeros(26)
    for _ in range(5):
        batch = rng.normal(rng.normal(size=26), 10.0 ** rng.uniform(-3, 3, 26), size=(rows, 26)).astype(np.float32)
        norm.record(batch)
        values = batch.astype(np.float64)
        count, mean, m2 = _merge(count, mean, m2, rows, values.mean(axis=0), values.var(axis=0) * rows)
        assert norm._new_count == count
        assert np.array_equal(norm._new_mean, mean) and np.array_equal(norm._new_m2, m2)


def test_mean_std_floor_clip_and_state():
    norm = MeanStd((2,), clip=1.0)
    norm.record(np.array([[1.0, 0.0], [1.0, 4.0]]))
    norm.update()
    assert norm.std[0] == pytest.approx(1e-2) and norm.std[1] == pytest.approx(2.0)
    assert norm(torch.tensor([[5.0, 100.0]])).tolist() == [[1.0, 1.0]]
    other = MeanStd((2,), clip=1.0)
    other.load_state_dict(norm.state_dict())
    np.testing.assert_array_equal(other.mean, norm.mean)


def test_return_normalizer_squashes_into_reward_range():
    norm = ReturnNormalizer(discount=0.9)
    assert float(norm(torch.tensor(0.0))) == pytest.approx(0.0)  # middle of [-10, 10]
    norm.record(np.array([-5.0, 0.5, 3.0]))
    norm.update()
    assert float(norm(torch.tensor(-50.0))) == pytest.approx(-50.0)
    assert float(norm(torch.tensor(50.0))) == pytest.approx(30.0)


# ----------------------------------------------------------------------------- networks
def test_critic_split_first_layer_equals_concat_linear():
    torch.manual_seed(0)
    critic = Critic(5, 2, (8, 8))
    obs, act = torch.randn(4, 5), torch.randn(3, 4, 2)
    weight = torch.cat([critic.w_obs, critic.w_act], 1)

    def reference(o, a):
        h = torch.relu(torch.nn.functional.linear(torch.cat([o, a], -1), weight, critic.b_in))
        h = torch.relu(critic.torso[0](h))
        return critic.value(h).squeeze(-1)

    tiled = obs.expand(3, 4, 5)
    torch.testing.assert_close(critic(obs, act), reference(tiled, act))
    torch.testing.assert_close(critic(obs, act[0]), reference(obs, act[0]))


def test_actor_head_ranges():
    actor = Actor(3, 2, (16,), std_min=1e-4, std_max=1.0)
    loc, scale = actor(torch.randn(50, 3) * 100)
    assert loc.abs().max() <= 1 and scale.min() >= 1e-4 and scale.max() <= 1.0


def test_polyak_update_math():
    model = ActorCritic(3, 1, MPOConfig(**SMALL))
    with torch.no_grad():
        for p in model.critic.parameters():
            p.add_(1.0)
    online = [p.detach().clone() for p in model.critic.parameters()]
    before = [p.detach().clone() for p in model.target_critic.parameters()]
    model.update_targets(0.1)
    for o, b, t in zip(online, before, model.target_critic.parameters()):
        torch.testing.assert_close(t, 0.9 * b + 0.1 * o)
    assert not any(p.requires_grad for p in model.target_actor.parameters())


# ----------------------------------------------------------------------------- updaters
def test_gaussian_helpers_match_torch_distributions():
    loc_p, loc_q = torch.randn(6, 2), torch.randn(6, 2)
    sp, sq = torch.rand(6, 2) + 0.1, torch.rand(6, 2) + 0.1
    x = torch.randn(6, 2)
    p, q = torch.distributions.Normal(loc_p, sp), torch.distributions.Normal(loc_q, sq)
    torch.testing.assert_close(gaussian_log_prob(x, loc_p, sp), p.log_prob(x))
    torch.testing.assert_close(gaussian_kl(loc_p, sp, loc_q, sq), torch.distributions.kl_divergence(p, q))


def test_e_step_temperature_gradient_is_epsilon_minus_kl():
    values = torch.randn(20, 7) * 3
    temperature = torch.tensor(0.7, requires_grad=True)
    weights, loss, grad = e_step(values, temperature, 0.1)
    loss.backward()
    kl = (weights * torch.log(weights * 20)).sum(0).mean()
    torch.testing.assert_close(temperature.grad, grad.detach())
    torch.testing.assert_close(grad.detach(), 0.1 - kl.detach())


def _reference_mpo_loss(actor, log_duals, obs, actions, values, t_loc, t_scale, cfg):
    """The MPO actor + dual losses written directly (differentiated by autograd)."""
    sp = torch.nn.functional.softplus
    pos = sp(log_duals) + 1e-8
    k = (len(log_duals) - 2) // 2
    temperature, penalty_t, a_mean, a_std = pos[0], pos[1], pos[2 : 2 + k], pos[2 + k :]

    def dual(q, eps, temp):
        tempered = q.detach() / temp
        w = torch.softmax(tempered, 0).detach()
        return w, temp * (eps + torch.logsumexp(tempered, 0).mean() - np.log(q.shape[0]))

    w, loss_t = dual(values, cfg.epsilon, temperature)
    costs = -torch.linalg.vector_norm(actions - actions.clamp(-1, 1), dim=-1)
    wp, loss_p = dual(costs, cfg.epsilon_penalty, penalty_t)
    w = w + wp
    loc, scale = actor(obs)
    fixed_std = torch.distributions.Normal(loc, t_scale)
    fixed_mean = torch.distributions.Normal(t_loc, scale)
    target = torch.distributions.Normal(t_loc, t_scale)
    loss = -(w * fixed_std.log_prob(actions).sum(-1)).sum(0).mean()
    loss = loss - (w * fixed_mean.log_prob(actions).sum(-1)).sum(0).mean()
    kl_m = torch.distributions.kl_divergence(target, fixed_std).mean(0)
    kl_s = torch.distributions.kl_divergence(target, fixed_mean).mean(0)
    loss = loss + (a_mean.detach() * kl_m).sum() + (a_std.detach() * kl_s).sum()
    loss = loss + (a_mean * (cfg.epsilon_mean - kl_m.detach())).sum()
    loss = loss + (a_std * (cfg.epsilon_std - kl_s.detach())).sum()
    return loss + loss_t + loss_p


def test_closed_form_actor_and_dual_gradients_match_autograd():
    import copy

    cfg = MPOConfig(**SMALL)
    torch.manual_seed(1)
    actor = Actor(3, 2, (16, 16))
    updater = MPOActorUpdater(actor, 2, cfg)
    with torch.no_grad():  # move the duals off their initial values
        updater.log_duals.copy_(torch.tensor([0.3, -0.5, 0.8, 1.2, 2.0, -1.0]))
    obs = torch.randn(32, 3)
    with torch.no_grad():
        loc, scale = actor(obs)
        t_loc, t_scale = (loc + 0.1 * torch.randn_like(loc)).clamp(-1, 1), scale * 1.2
        actions = t_loc + 1.5 * t_scale * torch.randn(20, 32, 2)  # some outside [-1, 1]
        values = 5 * actions.sum(-1) - actions.square().sum(-1)
    ref_actor = copy.deepcopy(actor)
    ref_duals = updater.log_duals.detach().clone().requires_grad_(True)
    _reference_mpo_loss(ref_actor, ref_duals, obs, actions, values, t_loc, t_scale, cfg).backward()
    grads = updater.gradients(obs, actions, values, t_loc, t_scale)
    torch.autograd.backward(grads.outputs, grads.output_grads)
    torch.testing.assert_close(grads.dual_grad, ref_duals.grad, rtol=1e-4, atol=1e-6)
    for p, q in zip(actor.parameters(), ref_actor.parameters()):
        torch.testing.assert_close(p.grad, q.grad, rtol=1e-4, atol=1e-6)


def _actor_step(values_fn, target_shift=0.0, steps=1):
    """Gradient steps of the duals (and actor) with Adam, as MPOUpdater does."""
    cfg = MPOConfig(**SMALL, action_penalization=False)
    torch.manual_seed(0)
    actor = Actor(3, 2, (16, 16))
    updater = MPOActorUpdater(actor, 2, cfg)
    optimizer = torch.optim.Adam(
        [{"params": actor.parameters(), "lr": cfg.lr_actor}, {"params": [updater.log_duals], "lr": 0.1}]
    )
    obs = torch.randn(64, 3)
    with torch.no_grad():
        loc, scale = actor(obs)
    loc = (loc + target_shift).detach()
    actions = loc + scale * torch.randn(20, 64, 2)
    infos = []
    for _ in range(steps):
        grads = updater.gradients(obs, actions, values_fn(actions), loc, scale)
        optimizer.zero_grad()
        torch.autograd.backward(grads.outputs, grads.output_grads)
        updater.log_duals.grad = grads.dual_grad
        optimizer.step()
        infos.append(grads.info)
    return updater, infos


def test_temperature_rises_when_weights_too_peaked_and_falls_when_flat():
    softplus = torch.nn.functional.softplus
    peaked, _ = _actor_step(lambda a: 100.0 * a.sum(-1))  # KL(weights||uniform) >> 0.1
    flat, _ = _actor_step(lambda a: torch.zeros(a.shape[:-1]))  # KL = 0 < 0.1
    start = softplus(torch.tensor(MPOConfig().initial_log_temperature))
    assert softplus(peaked.log_temperature).item() > start
    assert softplus(flat.log_temperature).item() < start


def test_alpha_mean_rises_when_mean_kl_exceeds_bound():
    far, infos = _actor_step(lambda a: a.sum(-1), target_shift=0.5)  # KL_mean >> 1e-3
    assert infos[0]["kl_mean"] > 1e-3
    near, infos_near = _actor_step(lambda a: a.sum(-1))  # KL_mean = 0 at the first step
    assert infos_near[0]["kl_mean"] == pytest.approx(0.0, abs=1e-12)
    start = MPOConfig().initial_log_alpha_mean
    assert (far.log_alpha_mean > start).all() and (near.log_alpha_mean < start).all()


def test_agent_update_runs_and_moves_targets():
    cfg = MPOConfig(
        **SMALL,
        batch_iterations=3,
        batch_size=8,
        steps_before_batches=10,
        steps_between_batches=5,
        num_samples=4,
        critic_num_samples=4,
    )
    agent = MPOAgent(3, 1, cfg, seed=0, num_envs=1)
    before = [p.clone() for p in agent.model.target_actor.parameters()]
    rng = np.random.default_rng(0)
    infos = []
    for t in range(12):
        obs = rng.normal(size=(1, 3)).astype(np.float32)
        info = agent.observe(obs, agent.act(obs), obs + 1, np.array([-1.0]), np.array([False]), np.array([t == 5]))
        infos.append(info)
    assert infos[8] is None and infos[9] is not None  # first block at 10 steps
    assert all(np.isfinite(v) for v in infos[9].values())
    assert agent.obs_normalizer.count == 10 and agent.updates == 3
    assert any(not torch.equal(b, p) for b, p in zip(before, agent.model.target_actor.parameters()))


# ---------------------------------------------------------------------------- env layout
def test_action_rescaler():
    box = gym.spaces.Box(np.array([-2.0, 0.0]), np.array([2.0, 10.0]), dtype=np.float64)
    rescale = ActionRescaler(box)
    np.testing.assert_allclose(rescale(np.array([0.5, -3.0])), [1.0, 0.0])
    np.testing.assert_allclose(rescale(np.array([1.0, 1.0])), [2.0, 10.0])


def test_env_group_reports_final_obs_on_truncation():
    group = EnvGroup("Pendulum-v1", 2, {"max_episode_steps": 3})
    packet, _ = group.reset(seed=1)
    for _ in range(3):
        packet, *_ = group.step(np.zeros((2, 1), np.float32))
    assert packet["truncated"].tolist() == [1, 1] and packet["terminated"].tolist() == [0, 0]
    assert not np.allclose(packet["next_obs"], packet["obs"])  # obs is after the reset


def test_env_group_state_roundtrip_is_exact():
    group = EnvGroup("Pendulum-v1", 2)
    group.reset(seed=3)
    state = group.get_state()
    actions = np.random.default_rng(0).uniform(-1, 1, (5, 2, 1)).astype(np.float32)
    first = [group.step(a)[0]["next_obs"] for a in actions]
    group.env_state = state
    second = [group.step(a)[0]["next_obs"] for a in actions]
    np.testing.assert_array_equal(np.array(first), np.array(second))


def test_vector_env_layout_and_seeds():
    envs = make_vector_env("Pendulum-v1", parallel=1, sequential=3)
    try:
        packet = flatten_packet(envs.reset(seed=[7])[0])
        assert packet["obs"].shape == (3, 3)
        assert len({tuple(o) for o in packet["obs"]}) == 3  # the 3 envs got different seeds
        again = flatten_packet(envs.reset(seed=[7])[0])
        np.testing.assert_array_equal(packet["obs"], again["obs"])
    finally:
        envs.close()


def test_group_vector_env_step_equals_sync_vector_env():
    """The copy-free in-process step returns what gymnasium's SyncVectorEnv returns."""
    kwargs = {"max_episode_steps": 4}  # episode ends (auto-resets inside the group) every 4 steps
    fast = make_vector_env("Pendulum-v1", parallel=1, sequential=3, env_kwargs=kwargs)
    plain = gym.vector.SyncVectorEnv([lambda: EnvGroup("Pendulum-v1", 3, kwargs)])
    assert isinstance(fast, GroupSyncVectorEnv)
    try:
        for envs in (fast, plain):
            envs.reset(seed=[5])
        rng = np.random.default_rng(0)
        for _ in range(10):
            actions = rng.uniform(-1, 1, (1, 3, 1)).astype(np.float32)
            got, want = fast.step(actions), plain.step(actions)
            assert got[0].keys() == want[0].keys()
            for key in want[0]:
                assert got[0][key].dtype == want[0][key].dtype, key
                np.testing.assert_array_equal(got[0][key], want[0][key])
            assert not got[2].any() and not got[3].any()
        assert fast.call("picklable") == plain.call("picklable")
    finally:
        fast.close()
        plain.close()
