"""n-step replay buffer over a fixed set of environments.

Layout: one row per vector step, one column per environment, a ring of
``capacity // num_envs`` rows. Each stored transition is kept as a valid k-step transition
``(o_t, a_t, R, o', D)`` at all times, with ``R = r_t + D_t r_{t+1} + ... + D_t...D_{t+k-2}
r_{t+k-1}``, ``D = D_t ... D_{t+k-1}`` and ``o' = o_{t+k}``, where ``D_i = discount`` if
step i did not terminate and 0 if it did. New steps extend the previous ``n - 1`` rows of
the same environment until k reaches ``n`` or the episode ends:

* a **termination** sets D to 0: the target does not bootstrap;
* a **truncation** (time limit) keeps D = discount**k and ``o'`` = the true last
  observation of the episode: the target bootstraps from it;
* either ends the accumulation, so no return crosses an episode boundary.

Rows near the write head are shorter than n steps but still consistent targets (this is
TonicRL's behaviour, since sampling is uniform over all stored rows).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch


class NStepReplay:
    """Uniform replay with n-step returns accumulated at insertion.

    Args:
        capacity: total transitions (all environments together).
        num_envs: environments writing one transition each per ``store`` call.
        obs_dim: observation size.
        act_dim: action size.
        n_step: maximal length of the returns.
        discount: discount factor.
        rng: numpy generator used for sampling (its state is checkpointed).
    """

    def __init__(
        self,
        capacity: int,
        num_envs: int,
        obs_dim: int,
        act_dim: int,
        n_step: int,
        discount: float,
        rng: np.random.Generator,
    ) -> None:
        if capacity < num_envs:
            raise ValueError("replay capacity must be at least num_envs")
        self.rows = capacity // num_envs
        self.num_envs = num_envs
        self.n_step = n_step
        self.discount = np.float32(discount)
        self.rng = rng
        shape = (self.rows, num_envs)
        self.obs = np.zeros(shape + (obs_dim,), np.float32)
        self.actions = np.zeros(shape + (act_dim,), np.float32)
        self.next_obs = np.zeros(shape + (obs_dim,), np.float32)
        self.rewards = np.zeros(shape, np.float32)
        self.discounts = np.zeros(shape, np.float32)
        self.resets = np.zeros(shape, bool)
        self.index = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size * self.num_envs

    def store(
        self,
        obs: np.ndarray,
        actions: np.ndarray,
        next_obs: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
    ) -> None:
        """Adds one transition per environment.

        Args:
            obs: observations the actions were chosen from, ``(num_envs, obs_dim)``.
            actions: actions taken (as sampled, before clipping), ``(num_envs, act_dim)``.
            next_obs: observations reached (the *final* observation if the episode ended,
                not the observation after the automatic reset).
            rewards: rewards, ``(num_envs,)``.
            terminated: true terminations (no bootstrapping).
            truncated: time-limit or other truncations (bootstrapping from ``next_obs``).
        """
        terminated = np.asarray(terminated, bool)
        rewards = np.asarray(rewards, np.float32)
        discounts = np.where(terminated, np.float32(0), self.discount).astype(np.float32)
        i = self.index
        self.obs[i] = obs
        self.actions[i] = actions
        self.next_obs[i] = next_obs
        self.rewards[i] = rewards
        self.discounts[i] = discounts
        self.resets[i] = terminated | np.asarray(truncated, bool)

        extend = np.ones(self.num_envs, bool)
        for back in range(1, min(self.size, self.n_step - 1) + 1):
            row = (i - back) % self.rows
            extend &= ~self.resets[row]
            if extend.all():  # the common case: whole rows, no index arrays (same numbers)
                self.rewards[row] += self.discounts[row] * rewards
                self.discounts[row] *= discounts
                self.next_obs[row] = next_obs
                continue
            if not extend.any():
                break
            cols = np.flatnonzero(extend)
            self.rewards[row, cols] += self.discounts[row, cols] * rewards[cols]
            self.discounts[row, cols] *= discounts[cols]
            self.next_obs[row, cols] = next_obs[cols]

        self.index = (i + 1) % self.rows
        self.size = min(self.size + 1, self.rows)

    def mark_boundary(self) -> None:
        """Ends every environment's episode at the last stored step (envs were reset)."""
        if self.size:
            self.resets[(self.index - 1) % self.rows] = True

    def sample(self, batch_size: int) -> dict[str, np.ndarray]:
        """Draws a uniform batch of (n-step) transitions.

        Returns:
            Dict with ``obs``, ``actions``, ``next_obs``, ``rewards`` (n-step returns) and
            ``discounts`` (product of discounts, 0 after a termination).
        """
        flat = self.rng.integers(self.size * self.num_envs, size=batch_size)
        rows, cols = np.divmod(flat, self.num_envs)
        return dict(
            obs=self.obs[rows, cols],
            actions=self.actions[rows, cols],
            next_obs=self.next_obs[rows, cols],
            rewards=self.rewards[rows, cols],
            discounts=self.discounts[rows, cols],
        )

    _ARRAYS = ("obs", "actions", "next_obs", "rewards", "discounts", "resets")

    def state_dict(self) -> dict[str, Any]:
        """Returns the stored rows (as tensors, for compact ``torch.save``) and counters."""
        return dict(
            index=self.index,
            size=self.size,
            rng=self.rng.bit_generator.state,
            **{k: torch.from_numpy(getattr(self, k)[: self.size]) for k in self._ARRAYS},
        )

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores ``state_dict()`` output into a buffer of the same geometry."""
        size = int(state["size"])
        if size > self.rows:
            raise ValueError("checkpointed replay is larger than this buffer")
        for key in self._ARRAYS:
            value = state[key]
            value = value.numpy() if isinstance(value, torch.Tensor) else np.asarray(value)
            getattr(self, key)[:size] = value
        self.index, self.size = int(state["index"]), size
        self.rng.bit_generator.state = state["rng"]
