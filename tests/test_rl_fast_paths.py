"""The fast paths of the MPO update give the same numbers as the plain computation.

``Critic._forward_many`` (buffered, no autograd) must equal ``Critic._forward_generic``
bit for bit, and ``MPOAgent._update_batch`` (targets under ``torch.inference_mode``, the
buffered target critic) must equal the update as it was written before (kept below as
``_reference_update_batch``: targets under ``torch.no_grad`` through the generic critic),
exactly, over several steps: weights, targets, duals, Adam state and diagnostics.
The benchmark's FLOP count is checked against torch's own ``FlopCounterMode``.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import torch
from torch.utils.flop_counter import FlopCounterMode

from myomorph.rl.agent import MPOAgent
from myomorph.rl.config import MPOConfig
from myomorph.rl.networks import Actor, Critic
from myomorph.rl.normalizers import ReturnNormalizer
from myomorph.rl.updaters import ExpectedSarsaUpdater


@pytest.mark.parametrize(
    "obs_dim,act_dim,sizes,normalizer", [(3, 1, (256, 256), False), (17, 6, (64, 32, 16), True), (5, 2, (8,), False)]
)
def test_buffered_many_sample_critic_equals_generic(obs_dim, act_dim, sizes, normalizer):
    torch.manual_seed(0)
    ret = ReturnNormalizer(0.99) if normalizer else None
    critic = Critic(obs_dim, act_dim, sizes, return_normalizer=ret)
    obs = torch.randn(30, obs_dim)
    for n in (20, 7, 20):  # changing geometry reallocates; same geometry reuses buffers
        actions = torch.randn(n, 30, act_dim)
        expected = critic._forward_generic(obs, actions).detach()
        with torch.no_grad():
            first = critic(obs, actions)
            second = critic(obs, actions * 2.0)  # must not overwrite ``first``
        with torch.inference_mode():
            third = critic(obs, actions)
        assert torch.equal(first, expected) and torch.equal(third, expected)
        assert not torch.equal(second, first)
        assert first.shape == (n, 30)


@pytest.mark.parametrize("chunk_rows", [1, 29, 64, 10**9])
def test_blocked_many_sample_critic_equals_generic_for_any_block(chunk_rows):
    torch.manual_seed(1)
    critic = Critic(6, 3, (256, 128))
    critic.CHUNK_ROWS = chunk_rows  # blocks of 1 sample, 1 sample (b = 30 > 29), 2 samples, all
    obs = torch.randn(30, 6)
    actions = torch.randn(9, 30, 3)
    with torch.inference_mode():
        fast = critic(obs, actions)
    assert torch.equal(fast, critic._forward_generic(obs, actions).detach())


@pytest.mark.parametrize("obs_dim,act_dim,sizes,chunk_rows", [(26, 4, (256, 256), 1024), (3, 1, (64, 32, 16), 29)])
def test_bfloat16_hidden_layers_move_the_values_by_about_one_percent_of_their_spread(
    obs_dim, act_dim, sizes, chunk_rows
):
    """MPOConfig.target_precision = "bfloat16": the tolerance the E-step and the target see."""
    torch.manual_seed(2)
    critic = Critic(obs_dim, act_dim, sizes)
    critic.CHUNK_ROWS = chunk_rows
    with torch.no_grad():  # a critic with some spread of values over the sampled actions
        critic.w_act.mul_(4.0)
    obs = torch.randn(100, obs_dim)
    actions = torch.randn(20, 100, act_dim)
    exact = critic._forward_generic(obs, actions).detach()
    with torch.inference_mode():
        low = critic(obs, actions, torch.bfloat16)
        again = critic(obs, actions)  # the float32 buffers are not the bfloat16 ones
    assert low.dtype == torch.float32 and low.shape == exact.shape
    assert torch.equal(again, exact)
    spread = exact.std(0).mean()  # what the E-step's softmax and the critic target compare
    assert (low - exact).abs().mean() < 0.02 * spread  # measured 0.7-1.3 %
    assert (low - exact).abs().max() < 0.15 * spread  # measured 4-11 %
    within = (low - low.mean(0)) - (exact - exact.mean(0))
    assert within.abs().mean() < 0.02 * spread
    assert not torch.equal(low, exact)  # it did run in bfloat16


@pytest.mark.parametrize("obs_dim,act_dim,sizes,chunk_rows", [(26, 4, (256, 256), 1024), (3, 1, (64, 32, 16), 29)])
def test_bfloat16_torso_fused_linear_relu_gives_the_unfused_bits(monkeypatch, obs_dim, act_dim, sizes, chunk_rows):
    """The bfloat16 torso runs as oneDNN's fused linear + ReLU: the same values as addmm then
    relu_ (the path without oneDNN), for whole and partial blocks."""
    from myomorph.rl import networks

    if networks._LINEAR_RELU is None:
        pytest.skip("no oneDNN in this torch build: the unfused path is the only one")
    torch.manual_seed(3)
    critic = Critic(obs_dim, act_dim, sizes)
    critic.CHUNK_ROWS = chunk_rows
    obs = torch.randn(100, obs_dim)
    actions = torch.randn(20, 100, act_dim)
    with torch.inference_mode():
        fused = critic(obs, actions, torch.bfloat16)
        monkeypatch.setattr(networks, "_LINEAR_RELU", None)
        unfused = critic(obs, actions, torch.bfloat16)
    assert torch.equal(fused, unfused)


def test_bfloat16_needs_the_many_sample_path():
    critic = Critic(3, 1, (8,))
    with pytest.raises(ValueError, match="hidden_dtype"):
        critic(torch.zeros(4, 3), torch.zeros(4, 1), torch.bfloat16)
    with pytest.raises(ValueError, match="target_precision"):
        MPOConfig(target_precision="float16")
    with pytest.raises(ValueError, match="needs activation 'relu'"):
        MPOConfig(target_precision="bfloat16", activation="tanh")


def test_bfloat16_on_a_cpu_without_bf16_units_warns(monkeypatch):
    import myomorph.rl.agent as agent_module

    monkeypatch.setattr(agent_module, "cpu_has_bf16_units", lambda: False)
    with pytest.warns(UserWarning, match="no bf16 matrix units"):
        MPOAgent(3, 1, MPOConfig(parallel=1, sequential=1, target_precision="bfloat16"))


@pytest.mark.parametrize("overrides", [{}, dict(critic_num_samples=5), dict(return_normalizer=True)])
def test_bfloat16_update_follows_the_float32_update_closely(overrides):
    exact = _filled_agent(4, 2, **overrides)
    low = _filled_agent(4, 2, target_precision="bfloat16", **overrides)
    start = [p.detach().clone() for p in exact.model.parameters()]
    for _ in range(3):
        batch = exact.replay.sample(exact.config.batch_size)
        info_exact = exact._update_batch(batch)
        info_low = low._update_batch(batch)
    for key in ("critic_loss", "q", "temperature"):
        assert torch.isclose(info_low[key], info_exact[key], rtol=0.05, atol=1e-4), key

    def distance(xs, ys):
        return float(torch.sqrt(sum(((x - y) ** 2).sum() for x, y in zip(xs, ys))))

    # the weights part by a small fraction of how far the updates moved them (measured 0.4-3 %;
    # Adam's first steps are about lr per weight whatever the gradient, so compare to that)
    params_low = [p.detach() for p in low.model.parameters()]
    params_exact = [p.detach() for p in exact.model.parameters()]
    assert distance(params_low, params_exact) < 0.1 * distance(params_exact, start)


@pytest.mark.parametrize(
    "obs_dim,act_dim,sizes,batch",
    [(3, 1, (256, 256), 100), (26, 4, (256, 256), 256), (5, 2, (8,), 7), (6, 3, (64, 32, 16), 33)],
)
def test_manual_critic_gradients_equal_autograd(obs_dim, act_dim, sizes, batch):
    torch.manual_seed(0)
    critic = Critic(obs_dim, act_dim, sizes)
    obs, actions, targets = torch.randn(batch, obs_dim), torch.randn(batch, act_dim), 5 * torch.randn(batch)
    values = critic(obs, actions)
    loss = torch.nn.functional.mse_loss(values, targets)
    loss.backward()
    manual_values, manual_loss, grads = critic.mse_gradients(obs, actions, targets)
    assert torch.equal(manual_values, values.detach()) and torch.equal(manual_loss, loss.detach())
    params = list(critic.parameters())
    assert len(grads) == len(params)
    for param, grad in zip(params, grads):
        assert torch.equal(grad, param.grad) and grad.is_contiguous()


@pytest.mark.parametrize(
    "obs_dim,act_dim,sizes,batch,std_range",
    [
        (3, 1, (256, 256), 100, (1e-4, 1.0)),
        (26, 4, (256, 256), 256, (1e-4, 1.0)),
        (5, 2, (8,), 7, (0.3, 0.6)),  # many stds clamped at both ends
        (6, 3, (64, 32, 16), 33, (0.2, 0.9)),
    ],
)
def test_manual_actor_gradients_equal_autograd(obs_dim, act_dim, sizes, batch, std_range):
    torch.manual_seed(0)
    actor = Actor(obs_dim, act_dim, sizes, std_min=std_range[0], std_max=std_range[1])
    obs = 3 * torch.randn(batch, obs_dim)
    grad_loc, grad_scale = torch.randn(batch, act_dim), torch.randn(batch, act_dim)
    loc, scale = actor(obs)
    torch.autograd.backward((loc, scale), (grad_loc, grad_scale))
    manual_loc, manual_scale, cache = actor.forward_cached(obs)
    assert torch.equal(manual_loc, loc.detach()) and torch.equal(manual_scale, scale.detach())
    grads = actor.output_gradients(cache, grad_loc, grad_scale)
    params = list(actor.parameters())
    assert len(grads) == len(params)
    for param, grad in zip(params, grads):
        assert torch.equal(grad, param.grad)


def test_manual_critic_gradients_refuse_other_critics():
    critic = Critic(3, 1, (8,), return_normalizer=ReturnNormalizer(0.99))
    assert not critic.has_manual_gradients
    with pytest.raises(ValueError, match="mse_gradients"):
        critic.mse_gradients(torch.zeros(2, 3), torch.zeros(2, 1), torch.zeros(2))


def _reference_update_batch(agent: MPOAgent, batch: dict) -> dict:
    """``MPOAgent._update_batch`` as written before the fast paths (the reference)."""
    cfg, dev = agent.config, agent.device
    t = {k: torch.as_tensor(v, device=dev) for k, v in batch.items()}
    obs, next_obs = agent._normalize(t["obs"]), agent._normalize(t["next_obs"])
    b = obs.shape[0]
    model = agent.model
    with torch.no_grad():
        if cfg.num_samples == cfg.critic_num_samples:
            both = torch.cat([next_obs, obs])
            loc, scale = model.target_actor(both)
            acts = agent._sample(loc, scale, cfg.num_samples)
            values = model.target_critic._forward_generic(both, acts)
            next_values, values = values[:, :b], values[:, b:]
            acts, loc, scale = acts[:, b:], loc[b:], scale[b:]
        else:
            next_loc, next_scale = model.target_actor(next_obs)
            next_acts = agent._sample(next_loc, next_scale, cfg.critic_num_samples)
            next_values = model.target_critic._forward_generic(next_obs, next_acts)
            loc, scale = model.target_actor(obs)
            acts = agent._sample(loc, scale, cfg.num_samples)
            values = model.target_critic._forward_generic(obs, acts)
        targets = ExpectedSarsaUpdater.targets(t["rewards"], t["discounts"], next_values)
    critic_loss, info = agent.critic_updater.loss(obs, t["actions"], targets)
    actor = agent.actor_updater.gradients(obs, acts, values, loc, scale)  # autograd outputs
    _reference_step(agent.updater, critic_loss, actor)
    info.update(actor.info)
    model.update_targets(cfg.target_coeff)
    return info


def _reference_step(updater, critic_loss, actor) -> None:
    """``MPOUpdater.step`` as written before its direct fused-Adam call (the reference)."""
    cfg = updater.config
    updater.optimizer.zero_grad(set_to_none=True)
    torch.autograd.backward((critic_loss,) + actor.outputs, (None,) + actor.output_grads)
    updater.duals.grad = actor.dual_grad
    if cfg.clip_critic > 0:
        torch.nn.utils.clip_grad_norm_(updater.critic_params, cfg.clip_critic, foreach=True)
    if cfg.clip_actor > 0:
        torch.nn.utils.clip_grad_norm_(updater.actor_params, cfg.clip_actor, foreach=True)
        torch.nn.utils.clip_grad_norm_([updater.duals], cfg.clip_actor)
    updater.optimizer.step()


def _filled_agent(obs_dim, act_dim, **overrides):
    cfg = MPOConfig(parallel=1, sequential=2, batch_size=32, buffer_size=1000, **overrides)
    agent = MPOAgent(obs_dim, act_dim, cfg, seed=7, num_envs=2)
    rng = np.random.default_rng(1)
    for _ in range(100):
        obs = rng.normal(size=(2, obs_dim)).astype(np.float32)
        agent.replay.store(
            obs,
            rng.normal(size=(2, act_dim)).astype(np.float32),
            obs + 0.1,
            rng.normal(size=2),
            rng.random(2) < 0.05,
            np.zeros(2, bool),
        )
        agent.obs_normalizer.record(obs)
    agent.obs_normalizer.update()
    return agent


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        dict(critic_num_samples=5),
        dict(return_normalizer=True, num_samples=4, critic_num_samples=4),
        dict(clip_actor=1e-3, clip_critic=1e-2),
        dict(activation="tanh"),  # no manual backward: autograd for both networks
    ],
)
def test_update_equals_reference_implementation(overrides):
    fast, ref = _filled_agent(4, 2, **overrides), _filled_agent(4, 2, **overrides)
    for step in range(6):
        if step == 3:  # a checkpoint round trip in between: the fused step must use the loaded state
            fast.load_state_dict(fast.state_dict())
        info_fast = fast._update_batch(fast.replay.sample(fast.config.batch_size))
        info_ref = _reference_update_batch(ref, ref.replay.sample(ref.config.batch_size))
        assert info_fast.keys() == info_ref.keys()
        for key in info_ref:
            assert torch.equal(info_fast[key], info_ref[key]), key
    assert fast.updater._fused_lists  # the direct fused-Adam path ran
    relu = fast.config.activation == "relu"
    assert fast.critic_updater.has_manual_gradients == (relu and not fast.config.return_normalizer)
    assert fast.actor_updater.actor.has_manual_gradients == relu
    for (name, a), b in zip(fast.model.state_dict().items(), ref.model.state_dict().values()):
        assert torch.equal(a, b), name
    assert torch.equal(fast.actor_updater.log_duals, ref.actor_updater.log_duals)
    states_fast = fast.updater.optimizer.state_dict()["state"]
    states_ref = ref.updater.optimizer.state_dict()["state"]
    for key in states_ref:
        for name in ("exp_avg", "exp_avg_sq", "step"):
            assert torch.equal(states_fast[key][name], states_ref[key][name])


def _load_benchmark():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "rl_speed.py"
    spec = importlib.util.spec_from_file_location("rl_speed_benchmark", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("overrides", [{}, dict(critic_num_samples=5)])
def test_benchmark_flop_count_matches_torch_flop_counter(overrides):
    agent = _filled_agent(3, 1, **overrides)
    batch = agent.replay.sample(agent.config.batch_size)
    with FlopCounterMode(display=False) as counter:
        agent._update_batch(batch)
    flops = _load_benchmark().mpo_update_flops(3, 1, agent.config)
    assert flops == counter.get_total_flops()
