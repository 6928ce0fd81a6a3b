"""The interface of a task: initial state, goal, observation terms, reward terms, termination."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import mujoco
import numpy as np

from myomorph.models.base import BodyModel
from myomorph.terms import ObsTerm


@dataclass
class StepResult:
    """What a task says about one control step."""

    reward: float
    terms: dict[str, float]
    terminated: bool = False
    info: dict[str, float] = field(default_factory=dict)


class Task(abc.ABC):
    """Base class for tasks. A task never looks at the morphology, only at the body and controls."""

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

    @abc.abstractmethod
    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData, control: np.ndarray) -> StepResult:
        """Reward terms and termination for the state reached after a control step."""

    def get_state(self) -> np.ndarray:
        """Task state that is not in MuJoCo's data (for pickling); none by default."""
        return np.zeros(0)

    def set_state(self, state: np.ndarray) -> None:
        """Restore what ``get_state`` returned."""
