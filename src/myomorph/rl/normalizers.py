"""Observation and return normalisers.

Both follow TonicRL's protocol: values are *recorded* at every environment step and the
statistics used by the networks are *refreshed* only when ``update()`` is called (after each
block of gradient steps), so that the networks see fixed statistics within a block.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch


class MeanStd:
    """Running mean and standard deviation of observations (per dimension).

    Statistics are merged exactly (Chan et al.'s parallel formula, in float64), so after
    ``update()`` ``mean`` and ``std`` equal ``numpy.mean`` / ``numpy.std`` (ddof 0) of all
    recorded values, except that ``std`` is floored at ``min_std``.

    Args:
        shape: shape of one observation.
        clip: if > 0, normalised values are clipped to [-clip, clip].
        min_std: floor of the standard deviation (TonicRL uses 1e-2).
        device: torch device of the normalisation tensors.
    """

    def __init__(
        self, shape: tuple[int, ...], clip: float = 0.0, min_std: float = 1e-2, device: str | torch.device = "cpu"
    ) -> None:
        self.shape = tuple(shape)
        self.clip = float(clip)
        self.min_std = float(min_std)
        self.device = torch.device(device)
        self.count = 0
        self.mean = np.zeros(self.shape, np.float64)
        self.m2 = np.zeros(self.shape, np.float64)
        self._new_count = 0
        self._new_mean = np.zeros(self.shape, np.float64)
        self._new_m2 = np.zeros(self.shape, np.float64)
        self._refresh()

    @property
    def std(self) -> np.ndarray:
        """Current standard deviation (population), floored at ``min_std``."""
        if self.count == 0:
            return np.ones(self.shape, np.float64)
        return np.maximum(np.sqrt(self.m2 / self.count), self.min_std)

    def record(self, values: np.ndarray) -> None:
        """Accumulates a batch of observations of shape ``(batch, *shape)``."""
        values = np.asarray(values, np.float64).reshape((-1,) + self.shape)
        n = len(values)
        # numpy.mean and numpy.var (ddof 0) of the batch, computed as numpy computes them (a
        # sum, then a division by the count; the var from the same mean) but sharing the mean:
        # bit-identical to ``values.mean(0)`` and ``values.var(0)`` (tested), at half the cost.
        mean = np.add.reduce(values, axis=0) / n
        deviations = values - mean
        np.multiply(deviations, deviations, out=deviations)
        var = np.add.reduce(deviations, axis=0) / n
        self._new_count, self._new_mean, self._new_m2 = _merge(
            self._new_count, self._new_mean, self._new_m2, n, mean, var * n
        )

    def update(self) -> None:
        """Folds the recorded values into the statistics used by ``__call__``."""
        if self._new_count == 0:
            return
        self.count, self.mean, self.m2 = _merge(
            self.count, self.mean, self.m2, self._new_count, self._new_mean, self._new_m2
        )
        self._new_count = 0
        self._new_mean = np.zeros(self.shape, np.float64)
        self._new_m2 = np.zeros(self.shape, np.float64)
        self._refresh()

    def __call__(self, values: torch.Tensor) -> torch.Tensor:
        """Normalises a tensor of observations with the current statistics."""
        out = (values - self._mean_t) / self._std_t
        if self.clip > 0:
            out = out.clamp(-self.clip, self.clip)
        return out

    def _refresh(self) -> None:
        self._mean_t = torch.as_tensor(self.mean, dtype=torch.float32, device=self.device)
        self._std_t = torch.as_tensor(self.std, dtype=torch.float32, device=self.device)

    def state_dict(self) -> dict[str, Any]:
        """Returns every number needed to continue exactly."""
        return dict(
            count=self.count,
            mean=self.mean.copy(),
            m2=self.m2.copy(),
            new_count=self._new_count,
            new_mean=self._new_mean.copy(),
            new_m2=self._new_m2.copy(),
        )

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores ``state_dict()`` output."""
        self.count = int(state["count"])
        self.mean = np.array(state["mean"], np.float64)
        self.m2 = np.array(state["m2"], np.float64)
        self._new_count = int(state["new_count"])
        self._new_mean = np.array(state["new_mean"], np.float64)
        self._new_m2 = np.array(state["new_m2"], np.float64)
        self._refresh()


def _merge(
    n_a: int, mean_a: np.ndarray, m2_a: np.ndarray, n_b: int, mean_b: np.ndarray, m2_b: np.ndarray
) -> tuple[int, np.ndarray, np.ndarray]:
    """Merges two (count, mean, sum of squared deviations) summaries."""
    if n_a == 0:
        return n_b, np.array(mean_b, np.float64), np.array(m2_b, np.float64)
    if n_b == 0:
        return n_a, mean_a, m2_a
    n = n_a + n_b
    delta = mean_b - mean_a
    mean = mean_a + delta * (n_b / n)
    m2 = m2_a + m2_b + delta**2 * (n_a * n_b / n)
    return n, mean, m2


class ReturnNormalizer:
    """Maps the critic's raw output into the range of achievable discounted returns.

    The raw output ``v`` becomes ``low + sigmoid(v) * (high - low)`` with ``low`` and
    ``high`` the smallest and largest reward seen so far (initially -1 and 1) divided by
    ``1 - discount``. This is TonicRL's ``Return`` normaliser, used by the paper for hopping.

    Args:
        discount: the discount factor (must be < 1).
        device: torch device of the bound tensors.
    """

    def __init__(self, discount: float, device: str | torch.device = "cpu") -> None:
        if not 0 <= discount < 1:
            raise ValueError("ReturnNormalizer needs 0 <= discount < 1")
        self.coefficient = 1.0 / (1.0 - discount)
        self.device = torch.device(device)
        self.min_reward = -1.0
        self.max_reward = 1.0
        self._new_min = np.inf
        self._new_max = -np.inf
        self._refresh()

    def record(self, rewards: np.ndarray) -> None:
        """Accumulates rewards."""
        rewards = np.asarray(rewards, np.float64)
        if rewards.size:
            self._new_min = min(self._new_min, float(rewards.min()))
            self._new_max = max(self._new_max, float(rewards.max()))

    def update(self) -> None:
        """Widens the bounds to the recorded rewards."""
        self.min_reward = min(self.min_reward, self._new_min)
        self.max_reward = max(self.max_reward, self._new_max)
        self._new_min, self._new_max = np.inf, -np.inf
        self._refresh()

    def __call__(self, raw: torch.Tensor) -> torch.Tensor:
        """Squashes raw critic outputs into [low, high]."""
        return self._low + torch.sigmoid(raw) * (self._high - self._low)

    def _refresh(self) -> None:
        self._low = torch.tensor(self.coefficient * self.min_reward, dtype=torch.float32, device=self.device)
        self._high = torch.tensor(self.coefficient * self.max_reward, dtype=torch.float32, device=self.device)

    def state_dict(self) -> dict[str, Any]:
        """Returns every number needed to continue exactly."""
        return dict(
            min_reward=self.min_reward, max_reward=self.max_reward, new_min=self._new_min, new_max=self._new_max
        )

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores ``state_dict()`` output."""
        self.min_reward = float(state["min_reward"])
        self.max_reward = float(state["max_reward"])
        self._new_min = float(state["new_min"])
        self._new_max = float(state["new_max"])
        self._refresh()
