"""``Trajectories``: simulated rollouts at the control step, what batch simulators produce and an
optimal-control task's ``episode_cost`` scores (a base type both layers import)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Trajectories:
    """Simulated trajectories at the control step, the initial state included.

    Attributes:
        qpos: (P, T + 1, nq) positions.
        qvel: (P, T + 1, nv) velocities.
        sensordata: (P, T + 1, nsensordata) the model's sensors (zero columns if it has none).
        diverged: (P,) True where the simulation blew up.
        dt: the control step (s).
    """

    qpos: np.ndarray
    qvel: np.ndarray
    sensordata: np.ndarray
    diverged: np.ndarray
    dt: float

    def __len__(self) -> int:
        return self.qpos.shape[0]

    def rollout(self, i: int) -> Trajectories:
        """Rollout ``i``, as a batch of one (views of the arrays)."""
        pick = slice(i, i + 1)
        return Trajectories(self.qpos[pick], self.qvel[pick], self.sensordata[pick], self.diverged[pick], self.dt)

    @staticmethod
    def concatenate(parts: list[Trajectories]) -> Trajectories:
        """The rollouts of ``parts`` (batches of the same model and step) as one batch, in order."""
        return Trajectories(
            np.concatenate([p.qpos for p in parts]),
            np.concatenate([p.qvel for p in parts]),
            np.concatenate([p.sensordata for p in parts]),
            np.concatenate([p.diverged for p in parts]),
            parts[0].dt,
        )
