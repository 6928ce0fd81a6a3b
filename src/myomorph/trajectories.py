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
