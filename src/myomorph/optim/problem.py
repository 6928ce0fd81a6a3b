"""An open-loop control problem: env + parametrisation + simulator + episodic cost."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from myomorph.envs import TASKS, make_env
from myomorph.envs.batch import Trajectories, make_simulator
from myomorph.optim.config import OCConfig
from myomorph.optim.controls import KnotControls

CostFunction = Callable[[Trajectories], tuple[np.ndarray, dict[str, np.ndarray]]]


def task_cost(env) -> CostFunction:
    """The episodic cost of the env's task (its ``episode_cost``), for a batch of rollouts."""
    task = env.unwrapped.task
    if not task.has_episode_cost:
        raise ValueError(f"task {task.name!r} has no episode_cost; it is not an optimal-control task")
    model = env.unwrapped.model
    return lambda traj: task.episode_cost(traj, model)


def episode_duration(env_args: dict[str, Any], env=None) -> float:
    """The task's episode length in seconds (its step limit times the env's control step)."""
    env = env if env is not None else make_env(**env_args)
    return TASKS[env_args["task"]].max_episode_steps * env.unwrapped.dt


@dataclass
class ControlProblem:
    """Scores populations of normalised knot vectors.

    Defaults are :class:`~myomorph.optim.config.OCConfig`'s; :meth:`from_config` builds one
    from a config.

    Args:
        env_args: ``make_env`` arguments (``task``, ``morphology``, and any env kwargs).
        duration: movement duration (s); 0 = the task's episode.
        c: control resolution (s): one knot every ``c`` seconds.
        interpolation: ``"hold"`` or ``"linear"``.
        divergence_penalty: the cost of a rollout that diverged (finite, counted).
        seed: the reset seed of the initial state.
        workers: threads or processes for the simulator.
        cost: an episodic cost; default the task's ``episode_cost``.
    """

    env_args: dict[str, Any]
    duration: float = OCConfig.duration
    c: float = OCConfig.c
    interpolation: str = OCConfig.interpolation
    divergence_penalty: float = OCConfig.divergence_penalty
    seed: int = OCConfig.reset_seed
    workers: int | None = None
    cost: CostFunction | None = None
    evaluations: int = field(default=0, init=False)
    diverged: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not np.isfinite(self.divergence_penalty):
            raise ValueError("divergence_penalty must be finite")
        self.env = make_env(**self.env_args)
        if self.duration <= 0:
            self.duration = episode_duration(self.env_args, self.env)
        low, high = self.env.action_space.low, self.env.action_space.high
        self.param = KnotControls(low, high, self.duration, self.c, self.env.dt, self.interpolation)
        self.simulator = make_simulator(self.env_args, self.seed, self.workers)
        if self.cost is None:
            self.cost = task_cost(self.env)

    @classmethod
    def from_config(cls, config: OCConfig, cost: CostFunction | None = None) -> ControlProblem:
        """The control problem an :class:`~myomorph.optim.config.OCConfig` describes."""
        return cls(
            config.env_args(),
            duration=config.duration,
            c=config.c,
            interpolation=config.interpolation,
            divergence_penalty=config.divergence_penalty,
            seed=config.reset_seed,
            workers=config.workers or None,
            cost=cost,
        )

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
