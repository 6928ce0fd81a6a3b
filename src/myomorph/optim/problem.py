"""An open-loop control problem: env + parametrisation + simulator + episodic cost."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from myomorph.envs import make_env
from myomorph.envs.batch import Trajectories, make_simulator
from myomorph.optim.controls import KnotControls

CostFunction = Callable[[Trajectories], tuple[np.ndarray, dict[str, np.ndarray]]]


def task_cost(env) -> CostFunction:
    """The episodic cost of the env's task (its ``episode_cost``), for a batch of rollouts."""
    task = env.unwrapped.task
    if not hasattr(task, "episode_cost"):
        raise ValueError(f"task {task.name!r} has no episode_cost; it is not an optimal-control task")
    model = env.unwrapped.model
    return lambda traj: task.episode_cost(traj, model)


@dataclass
class ControlProblem:
    """Scores populations of normalised knot vectors.

    Args:
        env_args: ``make_env`` arguments (``task``, ``morphology``, and any env kwargs).
        duration: movement duration (s).
        c: control resolution (s).
        interpolation: ``"hold"`` or ``"linear"``.
        divergence_penalty: the cost of a rollout that diverged (finite, counted).
        seed: the reset seed of the initial state.
        workers: threads or processes for the simulator.
        cost: an episodic cost; default the task's ``episode_cost``.
    """

    env_args: dict[str, Any]
    duration: float = 0.9
    c: float = 0.3
    interpolation: str = "hold"
    divergence_penalty: float = 1e6
    seed: int = 0
    workers: int | None = None
    cost: CostFunction | None = None
    evaluations: int = field(default=0, init=False)
    diverged: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not np.isfinite(self.divergence_penalty):
            raise ValueError("divergence_penalty must be finite")
        self.env = make_env(**self.env_args)
        low, high = self.env.action_space.low, self.env.action_space.high
        self.param = KnotControls(low, high, self.duration, self.c, self.env.dt, self.interpolation)
        self.simulator = make_simulator(self.env_args, self.seed, self.workers)
        if self.cost is None:
            self.cost = task_cost(self.env)

    @property
    def dim(self) -> int:
        return self.param.dim

    def rollouts(self, x: np.ndarray) -> Trajectories:
        """Simulate the candidates."""
        return self.simulator.simulate(self.param.controls(x))

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, Trajectories]:
        """Costs (P,) of candidates x (P, dim); diverged or non-finite costs become the penalty."""
        traj = self.rollouts(x)
        costs, _ = self.cost(traj)
        costs = np.asarray(costs, dtype=float).copy()
        bad = traj.diverged | ~np.isfinite(costs)
        costs[bad] = self.divergence_penalty
        self.evaluations += len(costs)
        self.diverged += int(bad.sum())
        return costs, traj

    def close(self) -> None:
        close = getattr(self.simulator, "close", None)
        if close:
            close()
