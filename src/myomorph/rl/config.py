"""Typed configuration of the MPO agent and of its environment layout.

Defaults follow the paper's Table 4 ("Common MPO settings" and the muscle point-reaching
column) and, where the paper is silent, TonicRL's MPO defaults (fabiopardo/tonic). Values
are validated at construction; loading from a dict or TOML rejects unknown keys.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

_ACTIVATIONS = ("relu", "tanh", "elu")
_ENV_STATE_MODES = ("auto", "pickle", "reseed")
_TARGET_PRECISIONS = ("float32", "bfloat16")


@dataclass(frozen=True)
class MPOConfig:
    """Hyperparameters of MPO (Abdolmaleki et al. 2018) as used by the paper.

    Step counts (``steps_before_batches``, ``steps_between_batches``) are in environment
    steps summed over all parallel and sequential environments, as in TonicRL.
    """

    # --- networks ---------------------------------------------------------------------------
    actor_sizes: tuple[int, ...] = (256, 256)
    """Hidden layer widths of the actor MLP."""
    critic_sizes: tuple[int, ...] = (256, 256)
    """Hidden layer widths of the critic MLP (input: normalised observation and action)."""
    activation: str = "relu"
    """Hidden activation of both MLPs: ``relu``, ``tanh`` or ``elu``."""
    std_min: float = 1e-4
    """Lower clamp of the policy's standard deviation (softplus head)."""
    std_max: float = 1.0
    """Upper clamp of the policy's standard deviation."""
    observation_normalizer: bool = True
    """Normalise observations with running mean and std (statistics refreshed after each
    block of updates, as in TonicRL)."""
    observation_clip: float = 0.0
    """Clip normalised observations to [-clip, clip]; 0 disables clipping."""
    return_normalizer: bool = False
    """Squash the critic output into the observed reward range / (1 - discount) (TonicRL's
    return normaliser; the paper enables it for hopping)."""

    # --- MPO actor update -------------------------------------------------------------------
    num_samples: int = 20
    """Actions sampled from the target policy per state in the E-step."""
    epsilon: float = 0.1
    """KL bound of the non-parametric E-step (temperature dual)."""
    epsilon_mean: float = 1e-3
    """KL bound on the change of the policy mean (M-step)."""
    epsilon_std: float = 1e-6
    """KL bound on the change of the policy standard deviation (M-step)."""
    epsilon_penalty: float = 1e-3
    """KL bound of the action-penalty objective (MO-MPO style)."""
    initial_log_temperature: float = 1.0
    """Initial pre-softplus value of the E-step temperature (and of the penalty temperature)."""
    initial_log_alpha_mean: float = 1.0
    """Initial pre-softplus value of the mean Lagrange multipliers."""
    initial_log_alpha_std: float = 10.0
    """Initial pre-softplus value of the std Lagrange multipliers."""
    min_log_dual: float = -18.0
    """Lower clamp of all pre-softplus dual variables, applied before each update."""
    per_dim_constraining: bool = True
    """Constrain the mean and std KL per action dimension (one multiplier per dimension)."""
    action_penalization: bool = True
    """Penalise sampled actions outside [-1, 1] with a second, KL-bounded objective."""

    # --- critic -----------------------------------------------------------------------------
    critic_num_samples: int = 20
    """Next actions sampled from the target policy for the Expected-SARSA target."""
    target_coeff: float = 0.005
    """Polyak coefficient tau: target <- (1 - tau) target + tau online, after every batch."""
    target_precision: str = "float32"
    """Precision of the target critic's hidden layers where an update evaluates it on the
    sampled actions (``(num_samples + critic_num_samples) * batch_size`` rows, most of an
    update's cost): ``float32``, or ``bfloat16`` for the CPU's bf16 matrix units (AMX,
    AVX-512-BF16; products accumulate in fp32, the value head stays in fp32). bfloat16 rounds
    the hidden activations to 8 significant bits: the Q values of the sampled actions move
    by about 1 % of their spread over the samples of a state on average, at most about 10 %
    (tested), and an update takes about 0.7x the time on such a CPU
    (``benchmarks/rl_speed.py``). Needs a ReLU torso. The default gives the same numbers as
    before the option existed."""

    # --- optimisation -----------------------------------------------------------------------
    lr_actor: float = 3e-4
    """Adam learning rate of the actor."""
    lr_critic: float = 1e-3
    """Adam learning rate of the critic (paper Table 4; TonicRL's default is 3e-4)."""
    lr_dual: float = 1e-2
    """Adam learning rate of the dual variables (temperatures and alphas)."""
    clip_actor: float = 0.0
    """Gradient-norm clip of the actor and, as in TonicRL, of the dual variables; 0 = none."""
    clip_critic: float = 0.0
    """Gradient-norm clip of the critic; 0 = none."""

    # --- replay and schedule ----------------------------------------------------------------
    buffer_size: int = 1_000_000
    """Replay capacity in transitions, shared equally by all environments."""
    batch_size: int = 100
    """Transitions per gradient step."""
    batch_iterations: int = 50
    """Gradient steps (batches) per update block."""
    steps_before_batches: int = 50_000
    """Environment steps collected before the first update block."""
    steps_between_batches: int = 50
    """Environment steps between two update blocks."""
    n_step: int = 3
    """Length of the n-step return stored in the replay."""
    discount: float = 0.99
    """Discount factor gamma."""

    # --- environments and runtime -----------------------------------------------------------
    parallel: int = 20
    """Worker processes (``AsyncVectorEnv``); 1 runs in-process (a ``SyncVectorEnv``)."""
    sequential: int = 10
    """Environments stepped in turn inside each worker; total envs = parallel * sequential."""
    env_state: str = "auto"
    """How checkpoints capture environment state: ``pickle`` (exact state, episodes run
    across epochs), ``reseed`` (every epoch starts with fresh episodes seeded from the root
    seed and the epoch) or ``auto`` (pickle when the envs pickle, else reseed)."""
    device: str = "cpu"
    """Torch device of the networks; bit-exact reproducibility is promised on CPU only."""
    torch_threads: int = 0
    """If > 0, ``torch.set_num_threads`` for the training process; 0 leaves torch's default."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "actor_sizes", tuple(self.actor_sizes))
        object.__setattr__(self, "critic_sizes", tuple(self.critic_sizes))
        _validate(self)

    @property
    def num_envs(self) -> int:
        """Total number of training environments (parallel * sequential)."""
        return self.parallel * self.sequential

    def replace(self, **changes: Any) -> MPOConfig:
        """Returns a copy with some fields changed (validated like ``from_dict``)."""
        return MPOConfig.from_dict({**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        """Returns the config as a plain, JSON- and TOML-friendly dict."""
        out = dataclasses.asdict(self)
        out["actor_sizes"] = list(self.actor_sizes)
        out["critic_sizes"] = list(self.critic_sizes)
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> MPOConfig:
        """Builds a config from a dict of overrides of the defaults.

        Args:
            values: field names to values; missing fields keep their defaults.

        Returns:
            The validated config.

        Raises:
            KeyError: a key is not a field of ``MPOConfig`` (the message names it).
            TypeError: a value has the wrong type.
            ValueError: a value is out of range.
        """
        known = {f.name: f for f in fields(cls)}
        unknown = [key for key in values if key not in known]
        if unknown:
            raise KeyError(f"unknown MPOConfig key(s): {', '.join(map(repr, unknown))}")
        kwargs = {key: _coerce(known[key], value, cls.__name__) for key, value in values.items()}
        return cls(**kwargs)

    @classmethod
    def from_toml(cls, path: str | Path, table: str | None = None) -> MPOConfig:
        """Reads a config from a TOML file (top level, or one table such as ``mpo``)."""
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
        if table is not None:
            data = data[table]
        return cls.from_dict(data)


def _coerce(spec: dataclasses.Field, value: Any, owner: str = "MPOConfig") -> Any:
    default = spec.default
    name = f"{owner}.{spec.name}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise TypeError(f"{name} must be a bool, got {value!r}")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)  # TOML/JSON users write 5e4
            raise TypeError(f"{name} must be an int, got {value!r}")
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"{name} must be a number, got {value!r}")
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise TypeError(f"{name} must be a string, got {value!r}")
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or not all(
            isinstance(v, int) and not isinstance(v, bool) for v in value
        ):
            raise TypeError(f"{name} must be a list of ints, got {value!r}")
        return tuple(value)
    return value


def _validate(cfg: MPOConfig) -> None:
    def check(condition: bool, message: str) -> None:
        if not condition:
            raise ValueError(f"MPOConfig: {message}")

    for name in ("actor_sizes", "critic_sizes"):
        sizes = getattr(cfg, name)
        check(len(sizes) > 0 and all(s > 0 for s in sizes), f"{name} must be positive widths")
    check(cfg.activation in _ACTIVATIONS, f"activation must be one of {_ACTIVATIONS}")
    check(0 < cfg.std_min <= cfg.std_max, "need 0 < std_min <= std_max")
    check(cfg.observation_clip >= 0, "observation_clip must be >= 0")
    for name in (
        "num_samples",
        "critic_num_samples",
        "batch_size",
        "batch_iterations",
        "n_step",
        "parallel",
        "sequential",
        "steps_between_batches",
    ):
        check(getattr(cfg, name) >= 1, f"{name} must be >= 1")
    for name in ("epsilon", "epsilon_mean", "epsilon_std", "epsilon_penalty", "lr_actor", "lr_critic", "lr_dual"):
        check(getattr(cfg, name) > 0, f"{name} must be > 0")
    for name in ("clip_actor", "clip_critic", "steps_before_batches", "torch_threads"):
        check(getattr(cfg, name) >= 0, f"{name} must be >= 0")
    check(0 < cfg.target_coeff <= 1, "target_coeff must be in (0, 1]")
    check(0 <= cfg.discount < 1, "discount must be in [0, 1)")
    check(cfg.buffer_size >= cfg.num_envs, "buffer_size must hold one row of all envs")
    check(cfg.env_state in _ENV_STATE_MODES, f"env_state must be one of {_ENV_STATE_MODES}")
    check(cfg.target_precision in _TARGET_PRECISIONS, f"target_precision must be one of {_TARGET_PRECISIONS}")
    check(
        cfg.target_precision == "float32" or cfg.activation == "relu",
        f"target_precision={cfg.target_precision!r} needs activation 'relu'",
    )
    for name in ("initial_log_temperature", "initial_log_alpha_mean", "initial_log_alpha_std", "min_log_dual"):
        check(math.isfinite(getattr(cfg, name)), f"{name} must be finite")


@dataclass(frozen=True)
class TrainSchedule:
    """How long an MPO run trains, and how often it tests and checkpoints.

    The one place these defaults are written: ``myomorph train``, ``myomorph.rl.train``,
    ``myomorph.rl.run_training`` and the runner's ``mpo`` learner all read them from here.
    """

    steps: int = 1_000_000
    """Total environment steps, all environments together."""
    epoch_steps: int = 20_000
    """Environment steps per epoch: the unit of logging, testing and checkpointing."""
    test_episodes: int = 5
    """Deterministic test episodes at the end of every epoch (0: none)."""
    checkpoint_every: int = 1
    """Epochs between two checkpoints (the last epoch is always checkpointed)."""

    def __post_init__(self) -> None:
        for name, low in (("steps", 1), ("epoch_steps", 1), ("test_episodes", 0), ("checkpoint_every", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"TrainSchedule.{name} must be an int, got {value!r}")
            if value < low:
                raise ValueError(f"TrainSchedule.{name} must be >= {low}, got {value}")

    def to_dict(self) -> dict[str, int]:
        """The schedule as a plain dict."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TrainSchedule:
        """A schedule from a dict of overrides; unknown keys are a ``KeyError`` naming them."""
        known = {f.name: f for f in fields(cls)}
        unknown = [key for key in values if key not in known]
        if unknown:
            raise KeyError(f"unknown TrainSchedule key(s): {', '.join(map(repr, unknown))}; known: {sorted(known)}")
        return cls(**{k: _coerce(known[k], v, cls.__name__) for k, v in values.items()})


def pendulum_config(**changes: Any) -> MPOConfig:
    """Settings suited to Gymnasium's Pendulum-v1 (one env, early and frequent updates).

    Args:
        **changes: further overrides.

    Returns:
        A config that solves Pendulum-v1 within about 20k steps.
    """
    base = dict(
        parallel=1,
        sequential=1,
        steps_before_batches=1000,
        steps_between_batches=50,
        batch_iterations=50,
        batch_size=100,
        buffer_size=100_000,
    )
    return MPOConfig.from_dict({**base, **changes})


__all__ = ["MPOConfig", "TrainSchedule", "pendulum_config"]
