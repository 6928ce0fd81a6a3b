"""The MPO agent: acting, storing transitions and the update schedule.

Random streams (all derived from one ``numpy.random.SeedSequence``): network initialisation,
exploration noise (a ``torch.Generator``), update sampling (a second ``torch.Generator``) and
replay sampling (a ``numpy.random.Generator``). The global torch and numpy RNGs are not used.
"""

from __future__ import annotations

import warnings
from collections import defaultdict
from typing import Any

import numpy as np
import torch

from myomorph.rl.config import MPOConfig
from myomorph.rl.networks import ActorCritic
from myomorph.rl.normalizers import MeanStd, ReturnNormalizer
from myomorph.rl.replay import NStepReplay
from myomorph.rl.updaters import ExpectedSarsaUpdater, MPOActorUpdater, MPOUpdater


def cpu_has_bf16_units() -> bool:
    """Whether oneDNN runs bfloat16 products natively on this CPU (torch has no public query)."""
    query = getattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", None)
    return bool(query()) if query is not None else False


def _torch_generator(seed_seq: np.random.SeedSequence, device: torch.device) -> torch.Generator:
    gen = torch.Generator(device=device)
    gen.manual_seed(int(seed_seq.generate_state(1, np.uint64)[0]))
    return gen


class MPOAgent:
    """Maximum a Posteriori Policy Optimisation with an n-step Expected-SARSA critic.

    Actions live in [-1, 1] per dimension (the trainer rescales them to the env's bounds).

    Args:
        obs_dim: observation size.
        act_dim: action size.
        config: hyperparameters.
        seed: root of the agent's random streams (an int or a ``SeedSequence``).
        num_envs: environments feeding ``observe`` (defaults to ``config.num_envs``).
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        config: MPOConfig,
        seed: int | np.random.SeedSequence = 0,
        num_envs: int | None = None,
    ) -> None:
        self.config = config
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.num_envs = num_envs or config.num_envs
        self.device = torch.device(config.device)
        seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        init_seq, explore_seq, update_seq, replay_seq = seq.spawn(4)

        self.obs_normalizer = MeanStd((obs_dim,), config.observation_clip, device=self.device)
        self.return_normalizer = ReturnNormalizer(config.discount, self.device) if config.return_normalizer else None
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(init_seq.generate_state(1, np.uint64)[0]))
            model = ActorCritic(obs_dim, act_dim, config, self.return_normalizer)
        self.model = model.to(self.device)
        self.actor_updater = MPOActorUpdater(self.model.actor, act_dim, config)
        self.critic_updater = ExpectedSarsaUpdater(self.model.critic)
        self.updater = MPOUpdater(self.model, self.actor_updater, config)
        self.replay = NStepReplay(
            config.buffer_size,
            self.num_envs,
            obs_dim,
            act_dim,
            config.n_step,
            config.discount,
            np.random.Generator(np.random.PCG64(replay_seq)),
        )
        # None keeps the target critic's sampled evaluations on the exact float32 path
        self._target_dtype = None if config.target_precision == "float32" else getattr(torch, config.target_precision)
        if self._target_dtype is not None and self.device.type == "cpu" and not cpu_has_bf16_units():
            warnings.warn(
                f"MPOConfig.target_precision={config.target_precision!r}: this CPU has no bf16 matrix "
                "units (AMX, AVX-512-BF16), so the update runs slower than with float32",
                stacklevel=2,
            )
        self.explore_gen = _torch_generator(explore_seq, self.device)
        self.update_gen = _torch_generator(update_seq, self.device)
        self.steps = 0
        self.last_update_steps = 0
        self.updates = 0

    # ----------------------------------------------------------------------------- acting
    def _normalize(self, obs: np.ndarray | torch.Tensor) -> torch.Tensor:
        obs = torch.as_tensor(obs, dtype=torch.float32, device=self.device)
        return self.obs_normalizer(obs) if self.config.observation_normalizer else obs

    @torch.inference_mode()
    def act(self, obs: np.ndarray) -> np.ndarray:
        """Samples exploration actions (unclipped Gaussian samples) for a batch of obs."""
        loc, scale = self.model.actor(self._normalize(obs))
        noise = torch.randn(loc.shape, generator=self.explore_gen, device=self.device)
        return (loc + scale * noise).cpu().numpy()

    @torch.inference_mode()
    def test_act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic actions (the policy mean) for a batch of observations."""
        loc, _ = self.model.actor(self._normalize(obs))
        return loc.cpu().numpy()

    # ------------------------------------------------------------------------- learning
    def observe(
        self,
        obs: np.ndarray,
        actions: np.ndarray,
        next_obs: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
    ) -> dict[str, float] | None:
        """Stores one vector step and runs an update block when the schedule says so.

        Returns:
            Mean diagnostics of the update block, or None if no update ran.
        """
        self.replay.store(obs, actions, next_obs, rewards, terminated, truncated)
        self.obs_normalizer.record(obs)
        if self.return_normalizer is not None:
            self.return_normalizer.record(rewards)
        self.steps += len(obs)
        cfg = self.config
        if self.steps >= cfg.steps_before_batches and self.steps - self.last_update_steps >= cfg.steps_between_batches:
            self.last_update_steps = self.steps
            return self.update()
        return None

    def update(self) -> dict[str, float]:
        """Runs ``batch_iterations`` gradient steps, then refreshes the normalisers."""
        sums: dict[str, torch.Tensor] = defaultdict(lambda: torch.zeros((), device=self.device))
        for _ in range(self.config.batch_iterations):
            batch = self.replay.sample(self.config.batch_size)
            for key, value in self._update_batch(batch).items():
                sums[key] += value
        self.obs_normalizer.update()
        if self.return_normalizer is not None:
            self.return_normalizer.update()
        self.updates += self.config.batch_iterations
        n = self.config.batch_iterations
        return {key: float(value) / n for key, value in sums.items()}

    def _update_batch(self, batch: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
        cfg, dev = self.config, self.device
        t = {k: torch.as_tensor(v, device=dev) for k, v in batch.items()}
        obs, next_obs = self._normalize(t["obs"]), self._normalize(t["next_obs"])
        b = obs.shape[0]
        model = self.model
        with torch.inference_mode():  # the targets: no autograd bookkeeping at all
            if cfg.num_samples == cfg.critic_num_samples:
                # One target evaluation for both updates: states = [next_obs, obs].
                both = torch.cat([next_obs, obs])
                loc, scale = model.target_actor(both)
                acts = self._sample(loc, scale, cfg.num_samples)
                values = model.target_critic(both, acts, self._target_dtype)
                next_values, values = values[:, :b], values[:, b:]
                acts, loc, scale = acts[:, b:], loc[b:], scale[b:]
            else:
                next_loc, next_scale = model.target_actor(next_obs)
                next_acts = self._sample(next_loc, next_scale, cfg.critic_num_samples)
                next_values = model.target_critic(next_obs, next_acts, self._target_dtype)
                loc, scale = model.target_actor(obs)
                acts = self._sample(loc, scale, cfg.num_samples)
                values = model.target_critic(obs, acts, self._target_dtype)
            targets = ExpectedSarsaUpdater.targets(t["rewards"], t["discounts"], next_values)
        targets = targets.clone()  # an inference tensor cannot be saved for backward
        critic_loss, critic_grads = None, None
        if self.critic_updater.has_manual_gradients:  # autograd's numbers without its graph
            critic_grads, info = self.critic_updater.gradients(obs, t["actions"], targets)
        else:
            critic_loss, info = self.critic_updater.loss(obs, t["actions"], targets)
        actor = self.actor_updater.gradients(obs, acts, values, loc, scale, manual=True)
        self.updater.step(critic_loss, actor, critic_grads)
        info.update(actor.info)
        model.update_targets(cfg.target_coeff)
        return info

    def _sample(self, loc: torch.Tensor, scale: torch.Tensor, n: int) -> torch.Tensor:
        noise = torch.randn((n,) + loc.shape, generator=self.update_gen, device=self.device)
        return loc + scale * noise

    # --------------------------------------------------------------------- checkpoints
    def state_dict(self, include_replay: bool = True) -> dict[str, Any]:
        """Everything needed to continue bit-identically (replay optional)."""
        state = dict(
            model=self.model.state_dict(),
            updater=self.updater.state_dict(),
            obs_normalizer=self.obs_normalizer.state_dict(),
            return_normalizer=(self.return_normalizer.state_dict() if self.return_normalizer is not None else None),
            explore_gen=self.explore_gen.get_state(),
            update_gen=self.update_gen.get_state(),
            steps=self.steps,
            last_update_steps=self.last_update_steps,
            updates=self.updates,
        )
        if include_replay:
            state["replay"] = self.replay.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores ``state_dict()`` output (the replay only if it was included)."""
        self.model.load_state_dict(state["model"])
        self.updater.load_state_dict(state["updater"])
        self.obs_normalizer.load_state_dict(state["obs_normalizer"])
        if self.return_normalizer is not None:
            self.return_normalizer.load_state_dict(state["return_normalizer"])
        self.explore_gen.set_state(state["explore_gen"])
        self.update_gen.set_state(state["update_gen"])
        self.steps = int(state["steps"])
        self.last_update_steps = int(state["last_update_steps"])
        self.updates = int(state["updates"])
        if "replay" in state:
            self.replay.load_state_dict(state["replay"])
