"""The env registry: every task x morphology of every domain as ``myomorph/<Task>-<morphology>-v0``.

The task families come from the body domains (:data:`myomorph.envs.domains.DOMAINS`); this module
only iterates over them. Registering is done by ``import myomorph``; ids keep their meaning
forever (a change is -v1).
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import mujoco

from myomorph.envs.base import MorphologyEnv
from myomorph.envs.domain import TaskEntry
from myomorph.envs.domains import DOMAINS


def _collect_tasks() -> dict[str, TaskEntry]:
    tasks: dict[str, TaskEntry] = {}
    for domain in DOMAINS:
        for name, entry in domain.tasks.items():
            if name in tasks:
                raise RuntimeError(f"task family {name!r} is declared by two domains")
            tasks[name] = entry
    return tasks


#: Every task family of every domain, by name.
TASKS: dict[str, TaskEntry] = _collect_tasks()


def env_id(task: str, morphology: str) -> str:
    """The registered id of a task x morphology."""
    return f"myomorph/{task}-{morphology}-v0"


def make_env(task: str, morphology: str, task_kwargs: dict[str, Any] | None = None, **env_kwargs) -> MorphologyEnv:
    """Build the env of a task family and morphology (what ``gymnasium.make`` calls).

    Args:
        task: a key of :data:`TASKS`.
        morphology: one of the task's morphologies.
        task_kwargs: overrides of the task's parameters.
        **env_kwargs: passed to :class:`MorphologyEnv` (``morphology_kwargs``, ``timestep``, ...);
            ``morphology_kwargs`` override the family's ``morphology_defaults`` key by key. A
            morphology with an entry in ``morphology_overrides`` is built by that factory
            (``env.morphology.name`` is still the requested name) or by the aliased registry
            name (``env.morphology.name`` is then the alias target).

    Raises:
        ValueError: on an unknown task or morphology, or bad parameters.
    """
    try:
        entry = TASKS[task]
    except KeyError:
        raise ValueError(f"unknown task {task!r}; known: {sorted(TASKS)}") from None
    if morphology not in entry.morphologies:
        raise ValueError(f"task {task!r} has no morphology {morphology!r}; choose from {list(entry.morphologies)}")
    try:
        task_obj = entry.task(**{**entry.task_defaults, **(task_kwargs or {})})
    except TypeError as err:
        raise ValueError(f"task {task!r}: {err}") from None
    task_obj.name = task
    morph_kwargs = {
        **entry.morphology_defaults.get(morphology, {}),
        **(env_kwargs.pop("morphology_kwargs", None) or {}),
    }
    override = entry.morphology_overrides.get(morphology)
    if override is None or isinstance(override, str):
        name = morphology if override is None else override
        return MorphologyEnv(entry.body(), name, task_obj, morphology_kwargs=morph_kwargs or None, **env_kwargs)
    try:
        morph = override(**morph_kwargs)
    except TypeError as err:
        raise ValueError(f"morphology {morphology!r} of task {task!r}: {err}") from None
    morph.name = morphology
    return MorphologyEnv(entry.body(), morph, task_obj, **env_kwargs)


def register_all() -> None:
    """Register every task x morphology with Gymnasium (idempotent)."""
    for task, entry in TASKS.items():
        for morph in entry.morphologies:
            gid = env_id(task, morph)
            if gid in gym.registry:
                continue
            gym.register(
                id=gid,
                entry_point="myomorph.envs.registry:make_env",
                kwargs={"task": task, "morphology": morph},
                max_episode_steps=entry.max_episode_steps,
            )


def list_envs() -> list[str]:
    """All registered myomorph env ids, sorted."""
    return sorted(env_id(t, m) for t, e in TASKS.items() for m in e.morphologies)


@functools.cache
def env_defaults(task: str) -> dict[str, Any]:
    """What :func:`make_env` uses for ``timestep`` and ``frame_skip`` when they are not given:
    the time step of the task's body MJCF and the body's frame skip.

    Raises:
        ValueError: on an unknown task.
    """
    try:
        body = TASKS[task].body()
    except KeyError:
        raise ValueError(f"unknown task {task!r}; known: {sorted(TASKS)}") from None
    return {"timestep": mujoco.MjSpec.from_file(str(body.xml_path)).option.timestep, "frame_skip": body.frame_skip}


def make(env_id_: str, **kwargs) -> gym.Env:
    """``gymnasium.make`` with a clear error for an unknown myomorph id."""
    if env_id_ not in gym.registry:
        known = list_envs()
        raise ValueError(f"unknown env id {env_id_!r}; myomorph registers: {', '.join(known)}")
    return gym.make(env_id_, **kwargs)


def agent_preset(task: str, morphology: str, preset: str) -> dict[str, Any]:
    """The learner settings a task family's domain declares under ``preset`` for ``morphology``.

    Raises:
        ValueError: on an unknown task, preset or morphology (the message lists the known ones).
    """
    try:
        presets = TASKS[task].agent_presets
    except KeyError:
        raise ValueError(f"unknown task {task!r}; known: {sorted(TASKS)}") from None
    if preset not in presets:
        raise ValueError(f"task {task!r} has no agent preset {preset!r}; known: {sorted(presets) or 'none'}")
    if morphology not in presets[preset]:
        raise ValueError(
            f"agent preset {preset!r} of task {task!r} has no settings for morphology "
            f"{morphology!r}; known: {sorted(presets[preset])}"
        )
    return dict(presets[preset][morphology])
