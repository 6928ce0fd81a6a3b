"""What a body domain declares: its body, its task families and their per-morphology settings.

A domain is one module under :mod:`myomorph.envs.domains` (like a dm_control suite domain):
the body model, the task families on it, each family's morphologies and episode length, the
per-morphology defaults matched to that body (torque limits, PD gains, muscle tables), the
per-body implementations of a morphology name, and the agent presets of its learners.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from myomorph.models import BodyModel
from myomorph.morphologies import Morphology
from myomorph.tasks import Task


@dataclass(frozen=True)
class TaskEntry:
    """How to build one task family's envs.

    Attributes:
        body: builds the body model.
        task: builds the task (called with ``task_defaults`` updated by the user's kwargs).
        morphologies: the morphology names registered for this family.
        max_episode_steps: Gymnasium's time limit.
        description: one line for ``myomorph envs``.
        task_defaults: keyword arguments of ``task``.
        morphology_defaults: morphology name -> its default keyword arguments on this body.
        morphology_overrides: morphology name -> another registry name (an alias) or a factory
            returning a :class:`~myomorph.morphologies.Morphology` (e.g. ``muscle`` as the
            Hill-type muscle on ArmHill).
        agent_presets: preset name -> morphology name -> learner settings (e.g. MPOConfig
            overrides), looked up by :func:`myomorph.envs.agent_preset`.
    """

    body: Callable[[], BodyModel]
    task: Callable[..., Task]
    morphologies: tuple[str, ...]
    max_episode_steps: int
    description: str
    task_defaults: dict[str, Any] = field(default_factory=dict)
    morphology_defaults: dict[str, dict[str, Any]] = field(default_factory=dict)
    morphology_overrides: dict[str, str | Callable[..., Morphology]] = field(default_factory=dict)
    agent_presets: dict[str, dict[str, dict[str, Any]]] = field(default_factory=dict)


@dataclass(frozen=True)
class Domain:
    """One body and its task families (``tasks``: family name -> :class:`TaskEntry`)."""

    name: str
    tasks: dict[str, TaskEntry]
