"""The interface of a task: initial state, goal, observation terms, reward terms, termination."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import mujoco
import numpy as np

from myomorph.models.base import BodyModel
from myomorph.terms import ObsTerm
from myomorph.trajectories import Trajectories


@dataclass
class StepResult:
    """What a task says about one control step."""

    reward: float
    terms: dict[str, float]
    terminated: bool = False
    info: dict[str, float] = field(default_factory=dict)


class Task(abc.ABC):
    """Base class for tasks. A task never looks at the morphology, only at the body and controls.

    An optimal-control task also scores batched rollouts with :meth:`episode_cost`
    (:class:`EpisodicCostTask` derives its per-step reward from that same cost).
    """

    name: str = "task"
    max_episode_steps: int = 1000

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        """Edit the spec before compile (the default changes nothing)."""

    @abc.abstractmethod
    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        """Resolve ids of sites and bodies the task reads."""

    @abc.abstractmethod
    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        """Set the initial state and sample the goal (``data`` was just reset to qpos0)."""

    @abc.abstractmethod
    def obs_terms(self) -> list[ObsTerm]:
        """The observation blocks the task contributes (after the joint and actuator terms)."""

    @abc.abstractmethod
    def observe(self, model: mujoco.MjModel, data: mujoco.MjData) -> list[np.ndarray]:
        """The observation blocks, matching ``obs_terms``."""

    def start(self, model: mujoco.MjModel, data: mujoco.MjData, dt: float) -> None:
        """Called once the reset state is computed (sensors, sites), with the control step ``dt``."""

    @abc.abstractmethod
    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData, control: np.ndarray) -> StepResult:
        """Reward terms and termination for the state reached after a control step."""

    def episode_cost(self, traj: Trajectories, model: mujoco.MjModel) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The episodic cost ``(cost (P,), terms)`` of batched rollouts, for OC and MPC.

        Raises:
            NotImplementedError: the task is scored per step only (an RL task).
        """
        raise NotImplementedError(f"task {self.name!r} has no episode cost; it is not an optimal-control task")

    @property
    def has_episode_cost(self) -> bool:
        """Whether the task implements :meth:`episode_cost` (can be optimised by OC and MPC)."""
        return type(self).episode_cost is not Task.episode_cost

    def get_state(self) -> np.ndarray:
        """Task state that is not in MuJoCo's data (for pickling); none by default."""
        return np.zeros(0)

    def set_state(self, state: np.ndarray) -> None:
        """Restore what ``get_state`` returned."""


class EpisodicCostTask(Task):
    """A task scored by an episodic cost (OC/MPC), stepped in an env with the same numbers.

    The per-step reward is minus the increase of :meth:`episode_cost` over the episode so far
    (the env records the state after every control step), so the per-step rewards of an
    episode sum to minus its batched cost and each term appears in ``info["cost_terms"]`` (its
    increment) and ``info["reward_terms"]`` (minus that). Subclasses implement
    :meth:`episode_cost` and may add per-step information with :meth:`step_info`.
    """

    def __init__(self) -> None:
        self._history: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._dt = 0.0
        self._totals: dict[str, float] = {}

    def step_info(self, model: mujoco.MjModel, data: mujoco.MjData, traj: Trajectories) -> dict:
        """Extra ``info`` entries for the state after a control step (``traj``: the episode so far)."""
        return {}

    def start(self, model, data, dt) -> None:
        self._dt = float(dt)
        self._history = [(data.qpos.copy(), data.qvel.copy(), data.sensordata.copy())]
        self._totals = {}

    def history(self) -> Trajectories:
        """The episode so far as a batch of one trajectory."""
        qpos, qvel, sensors = (np.stack(x)[None] for x in zip(*self._history))
        return Trajectories(qpos, qvel, sensors, np.zeros(1, dtype=bool), self._dt)

    def evaluate(self, model, data, control) -> StepResult:
        if not self._history:
            raise RuntimeError(f"task {self.name!r}: evaluate before start (the env starts it at reset)")
        self._history.append((data.qpos.copy(), data.qvel.copy(), data.sensordata.copy()))
        traj = self.history()
        _, terms = self.episode_cost(traj, model)
        totals = {k: float(v[0]) for k, v in terms.items() if k != "divergence"}
        cost = {k: v - self._totals.get(k, 0.0) for k, v in totals.items()}
        self._totals = totals
        info = {"cost_terms": cost, **self.step_info(model, data, traj)}
        return StepResult(-sum(cost.values()), {k: -v for k, v in cost.items()}, False, info)

    def get_state(self) -> np.ndarray:
        """The episode so far, flat: step count, control step, then each recorded state."""
        flat = [np.concatenate(state) for state in self._history]
        return np.concatenate([[len(flat), self._dt], *flat]) if flat else np.zeros(2)

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=float)
        n, self._dt = int(state[0]), float(state[1])
        self._history, self._totals = [], {}
        if n == 0:
            return
        rows = state[2:].reshape(n, -1)
        sizes = self._state_sizes
        for row in rows:
            self._history.append(tuple(np.array(part) for part in np.split(row, np.cumsum(sizes)[:-1])))
        if n > 1:
            _, terms = self.episode_cost(self.history(), self._model)
            self._totals = {k: float(v[0]) for k, v in terms.items() if k != "divergence"}

    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        """Subclasses call this from their ``bind``: it keeps the sizes of a recorded state."""
        self._model = model
        self._state_sizes = (model.nq, model.nv, model.nsensordata)
