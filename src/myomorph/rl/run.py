"""One MPO run from a plain dict (``myomorph.rl.run_training``), for scripts and runners."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from myomorph.rl.config import MPOConfig, TrainSchedule
from myomorph.rl.trainer import train

_SCHEDULE_KEYS = tuple(TrainSchedule().to_dict())

RUN_KEYS = {
    "env_id": "Gymnasium id of the env (required), e.g. 'Pendulum-v1' or 'myomorph/...'",
    "env_kwargs": "dict of keyword arguments for gymnasium.make (default {})",
    **{key: f"TrainSchedule.{key} (default {value})" for key, value in TrainSchedule().to_dict().items()},
    "agent": "dict of MPOConfig overrides (default {}: the paper's settings)",
    "verbose": "print a progress line per epoch (default False)",
}
"""Keys accepted by ``run_training``."""


def run_training(config: dict[str, Any], run_dir: Path, seed: int) -> dict[str, Any]:
    """Trains (or resumes, or just reports) one MPO run described by a plain dict.

    Args:
        config: keys of ``RUN_KEYS``; unknown keys are an error naming them.
        run_dir: the run's directory; a checkpoint there is resumed exactly, a finished run
            returns its stored result without training.
        seed: root seed of the run.

    Returns:
        ``test_return_mean``, ``test_return_std``, ``train_return_mean``, ``steps``,
        ``epochs``, ``wall_time`` (seconds, summed over sessions) and ``env_state``.

    Raises:
        KeyError: unknown keys in ``config`` or in ``config["agent"]``.
    """
    unknown = [key for key in config if key not in RUN_KEYS]
    if unknown:
        raise KeyError(f"unknown run_training key(s): {', '.join(map(repr, unknown))}; known: {sorted(RUN_KEYS)}")
    if "env_id" not in config:
        raise KeyError("run_training needs 'env_id'")
    agent = MPOConfig.from_dict(dict(config.get("agent", {})))
    schedule = TrainSchedule.from_dict({k: config[k] for k in _SCHEDULE_KEYS if k in config})
    return train(
        config["env_id"],
        agent,
        seed=int(seed),
        out_dir=Path(run_dir),
        env_kwargs=dict(config.get("env_kwargs", {})),
        verbose=bool(config.get("verbose", False)),
        **schedule.to_dict(),
    )
