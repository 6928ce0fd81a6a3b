"""Typed, validated configs of the open-loop optimal control (``cmaes``) and MPC (``mpc``) learners.

Each is a frozen dataclass with a docstring per field, like :class:`myomorph.rl.config.MPOConfig`.
Every default is written here once: the experiment specs (through the runner), the Python API
(:class:`~myomorph.optim.problem.ControlProblem`, :func:`~myomorph.optim.cmaes.optimize`,
:func:`~myomorph.optim.mpc.closed_loop`) and the CLI all read them from these classes.
``from_dict`` rejects unknown keys (naming them) and values of the wrong type::

    cfg = OCConfig.from_dict({"morphology": "torque", "c": 0.15})
    cfg.to_dict()   # the plain dict the runner hashes and writes to config.json
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from typing import Any

from myomorph.envs import TASKS
from myomorph.perturbations import AddedMass, HipForce

INTERPOLATIONS = ("hold", "linear")
"""How open-loop controls go between knots (:class:`~myomorph.optim.controls.KnotControls`)."""


class TypedConfig:
    """Shared behaviour of the frozen config dataclasses: ``from_dict``, ``to_dict``, ``replace``.

    Fields named in ``OPTIONAL`` are left out of ``to_dict`` (and ``defaults``) while at their
    default: fields added later keep the resolved configs, and so the run ids, of existing runs
    (``optional_defaults`` lists them, for spec checks).
    """

    OPTIONAL: typing.ClassVar[tuple[str, ...]] = ()

    @classmethod
    def from_dict(cls, values: dict[str, Any]):
        """A validated config from a dict of overrides of the defaults.

        Raises:
            KeyError: a key is not a field (the message names it).
            TypeError: a value has the wrong type (the message names the field).
            ValueError: a value is out of range.
        """
        hints = typing.get_type_hints(cls)
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = [key for key in values if key not in known]
        if unknown:
            raise KeyError(
                f"unknown {cls.__name__} key(s): {', '.join(map(repr, unknown))} (known: {', '.join(sorted(known))})"
            )
        return cls(**{key: _coerce(cls.__name__, key, hints[key], value) for key, value in values.items()})

    def to_dict(self) -> dict[str, Any]:
        """The config as a plain JSON- and TOML-friendly dict (tuples become lists); ``OPTIONAL``
        fields only where they differ from their default."""
        return {
            f.name: _plain(getattr(self, f.name))
            for f in dataclasses.fields(self)
            if not (f.name in self.OPTIONAL and getattr(self, f.name) == f.default)
        }

    @classmethod
    def optional_defaults(cls) -> dict[str, Any]:
        """The ``OPTIONAL`` fields at their defaults (plain values)."""
        return {f.name: _plain(f.default) for f in dataclasses.fields(cls) if f.name in cls.OPTIONAL}

    def replace(self, **changes: Any):
        """A copy with some fields changed (validated like ``from_dict``)."""
        return type(self).from_dict({**self.to_dict(), **changes})

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        """``cls().to_dict()``: every field at its default."""
        return cls().to_dict()


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _coerce(owner: str, name: str, hint: Any, value: Any) -> Any:
    """``value`` checked against the field's annotation (and ints accepted for floats)."""
    where = f"{owner}.{name}"
    args = typing.get_args(hint)
    if type(None) in args:  # an optional free-form table
        if value is None:
            return None
        if not isinstance(value, dict):
            raise TypeError(f"{where} must be a table (dict) or None, got {value!r}")
        return dict(value)
    if hint is bool:
        if not isinstance(value, bool):
            raise TypeError(f"{where} must be a bool, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{where} must be an int, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"{where} must be a number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise TypeError(f"{where} must be a string, got {value!r}")
        return value
    if typing.get_origin(hint) is tuple:
        if (
            not isinstance(value, (list, tuple))
            or len(value) != len(args)
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            raise TypeError(f"{where} must be a list of {len(args)} numbers, got {value!r}")
        return tuple(float(v) for v in value)
    raise TypeError(f"{where}: unsupported field type {hint!r}")  # pragma: no cover


def _check(owner: str, condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(f"{owner}: {message}")


@dataclass(frozen=True)
class OCConfig(TypedConfig):
    """Open-loop optimal control with CMA-ES (the ``cmaes`` learner; paper Sections 3.1, 4.1).

    The optimiser's seed is not a field: the runner derives it from the run's root seed (the
    ``"cmaes"`` stream of ``RunContext.int_seed``), while ``reset_seed`` fixes the problem.
    """

    task: str = "ArmHillSmoothReach"
    """The env's task family (a ``make_env`` name), e.g. ``ArmHillSmoothReach``, ``ArmHillBallHit``."""
    morphology: str = "muscle"
    """The env's morphology (a ``make_env`` name), e.g. ``muscle``, ``torque``, ``pd-gains``."""
    morphology_kwargs: dict | None = None
    """Overrides of the family's morphology parameters (a free-form table; None: none)."""
    task_kwargs: dict | None = None
    """Task parameters passed to ``make_env`` (a free-form table; None: none)."""
    env_kwargs: dict | None = None
    """Further ``make_env`` keyword arguments, e.g. ``{"timestep": 0.0005}`` (None: none)."""
    duration: float = 0.0
    """Movement duration (s); 0 = the task's episode (0.9 s smooth reaching, 0.7 s ball serve)."""
    c: float = 0.3
    """Control resolution (s): the open-loop controls have one knot every ``c`` seconds."""
    interpolation: str = "hold"
    """Between knots: ``hold`` (piecewise constant) or ``linear``."""
    popsize: int = 36
    """CMA-ES population (the same budget for every morphology)."""
    generations: int = 100
    """CMA-ES generations."""
    sigma: float = 0.2
    """Initial CMA-ES step size, in actions normalised to [0, 1]."""
    x0: float = 0.5
    """Initial CMA-ES mean, in actions normalised to [0, 1]."""
    divergence_penalty: float = 1e6
    """Finite cost of a diverged rollout (such rollouts are counted in the log)."""
    workers: int = 0
    """Threads or processes for the rollouts; 0 = all cores."""
    reset_seed: int = 0
    """Reset seed of the initial state: the task's, the same for every run seed; -1 = the run's
    ``"reset"`` stream of its root seed (a stream apart from the optimiser's)."""

    def __post_init__(self) -> None:
        name = type(self).__name__
        _check(name, self.task in TASKS, f"unknown task {self.task!r}; known: {sorted(TASKS)}")
        if self.task in TASKS:
            known = TASKS[self.task].morphologies
            _check(
                name,
                self.morphology in known,
                f"task {self.task!r} has no morphology {self.morphology!r}; choose from {list(known)}",
            )
        _check(name, self.duration >= 0, f"duration must be >= 0 (0: the task's episode), got {self.duration!r}")
        _check(name, self.c > 0, f"c (the control resolution) must be positive, got {self.c!r}")
        _check(
            name,
            self.interpolation in INTERPOLATIONS,
            f"interpolation must be one of {INTERPOLATIONS}, got {self.interpolation!r}",
        )
        _check(name, self.popsize >= 2, f"popsize must be >= 2, got {self.popsize!r}")
        _check(name, self.generations >= 0, f"generations must be >= 0, got {self.generations!r}")
        _check(name, self.sigma > 0, f"sigma must be positive, got {self.sigma!r}")
        _check(name, 0.0 <= self.x0 <= 1.0, f"x0 must be in [0, 1] (normalised actions), got {self.x0!r}")
        _check(
            name,
            math.isfinite(self.divergence_penalty),
            f"divergence_penalty must be finite, got {self.divergence_penalty!r}",
        )
        _check(name, self.workers >= 0, f"workers must be >= 0 (0: all cores), got {self.workers!r}")
        _check(
            name,
            self.reset_seed >= -1,
            f'reset_seed must be >= 0 (or -1: the run\'s "reset" stream), got {self.reset_seed!r}',
        )

    def env_args(self) -> dict[str, Any]:
        """``make_env`` keyword arguments of the env."""
        return {
            "task": self.task,
            "morphology": self.morphology,
            "morphology_kwargs": dict(self.morphology_kwargs or {}),
            "task_kwargs": dict(self.task_kwargs or {}),
            **(self.env_kwargs or {}),
        }


@dataclass(frozen=True)
class MPCConfig(OCConfig):
    """CMA-ES warm start (the :class:`OCConfig` fields), then model predictive control on a plant
    that may carry an unknown load or hip force (the ``mpc`` learner; paper Section 4.2, Figs. 7, 9 and 13)."""

    OPTIONAL: typing.ClassVar[tuple[str, ...]] = ("hip_force", "hip_force_body", "hip_force_window")

    t_pred: float = 0.3
    """Prediction horizon (s)."""
    knot: float = 0.1
    """Spacing (s) of the correction knots over the horizon (not ``c``: that is the warm start's)."""
    maxeval: int = 0
    """BOBYQA evaluations per control step, at least 2n + 1 for the n decision variables of a
    window (BOBYQA's first model); 0 = 2n + 1 + ``maxeval_extra``."""
    maxeval_extra: int = 20
    """With ``maxeval = 0``: the evaluations per control step after BOBYQA's 2n + 1 model-building
    ones (so one budget fits every morphology and horizon of a sweep)."""
    load_mass: float = 0.0
    """Mass (kg) of the unknown load on the plant; 0 = none."""
    load_body: str = "forearm"
    """The plant's body that carries the load."""
    load_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Position of the load in that body's frame (m)."""
    hip_force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """World-frame force (N) on the plant's ``hip_force_body`` during ``hip_force_window``,
    unknown to the prediction model (:class:`~myomorph.perturbations.HipForce`); zeros = none."""
    hip_force_body: str = "pelvis"
    """The plant's body that ``hip_force`` pushes."""
    hip_force_window: tuple[float, float] = (0.45, 0.5)
    """When ``hip_force`` acts (s since reset): start <= t < stop (paper Fig. 9: 0.45 to 0.5 s)."""
    tail: str = "plan"
    """What follows the optimised window in each prediction: ``"plan"``, the rest of the current
    plan to the episode's end (the whole episode is scored; never worse than the warm start on
    the nominal plant), or ``"none"`` (greedy: scored to the window's end). ``optim/mpc.py``."""

    def __post_init__(self) -> None:
        super().__post_init__()
        name = type(self).__name__
        _check(name, self.t_pred > 0, f"t_pred must be positive, got {self.t_pred!r}")
        _check(name, self.knot > 0, f"knot must be positive, got {self.knot!r}")
        _check(name, self.maxeval >= 0, f"maxeval must be >= 0 (0: 2n + 1 + maxeval_extra), got {self.maxeval!r}")
        _check(name, self.maxeval_extra >= 0, f"maxeval_extra must be >= 0, got {self.maxeval_extra!r}")
        _check(name, self.load_mass >= 0, f"load_mass must be >= 0, got {self.load_mass!r}")
        _check(name, self.tail in ("plan", "none"), f"tail must be 'plan' or 'none', got {self.tail!r}")
        _check(name, all(math.isfinite(f) for f in self.hip_force), f"hip_force must be finite, got {self.hip_force!r}")
        _check(
            name,
            0 <= self.hip_force_window[0] < self.hip_force_window[1],
            f"hip_force_window must be (start, stop) with 0 <= start < stop, got {self.hip_force_window!r}",
        )

    def plant_perturbations(self) -> list:
        """The plant's unknown perturbations: the load (``load_mass``) and the hip force, where set."""
        out = []
        if self.load_mass > 0:
            out.append(AddedMass(self.load_body, self.load_mass, tuple(self.load_pos)))
        if any(self.hip_force):
            out.append(HipForce(tuple(self.hip_force), self.hip_force_body, *self.hip_force_window))
        return out


__all__ = ["INTERPOLATIONS", "MPCConfig", "OCConfig", "TypedConfig"]
