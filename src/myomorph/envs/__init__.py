"""Gymnasium environments: body model x morphology x task, declared per body in ``domains/``."""

from myomorph.envs.base import MorphologyEnv
from myomorph.envs.domain import Domain, TaskEntry
from myomorph.envs.registry import (
    TASKS,
    agent_preset,
    env_defaults,
    env_id,
    list_envs,
    make,
    make_env,
    register_all,
)

__all__ = [
    "Domain",
    "MorphologyEnv",
    "TASKS",
    "TaskEntry",
    "agent_preset",
    "env_defaults",
    "env_id",
    "list_envs",
    "make",
    "make_env",
    "register_all",
]
