"""Parameter sets of the Hill-type muscle-tendon model (Haeufle et al. 2014) and of the
Hatze activation dynamics (simplified by Rockenfeller et al. 2015).

All quantities are SI: lengths in m, forces in N, velocities in m/s, times in s.
Dimensionless shape parameters keep the names of REFERENCE.md section 3.

* :class:`HillParams` -- one muscle (floats), frozen and validated.
* :class:`HillParamsArray` -- several muscles stacked into read-only arrays of shape
  ``(n_muscles,)``; the model functions broadcast them over ``(batch..., n_muscles)``.
* :class:`ActivationParams` -- activation dynamics, muscle non-specific (one set shared by all
  muscles, as in the paper, Suppl. A.2).
* :func:`mus01` -- the paper-supplement set (``muscle_param_mus01``).
* :func:`standard` -- the later standard set (``dF_SEE0 = 0.4 F_max``).

Derived constants (``K_PEE``, ``l_PEE0``, ``d_max``, ``l_nll``, ``nu_SEE``, ``K_nl``, ``K_l``)
are properties of both parameter classes; for :class:`HillParamsArray` they are arrays.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

__all__ = [
    "HILL_FIELDS",
    "ActivationParams",
    "HillParams",
    "HillParamsArray",
    "mus01",
    "standard",
    "stack_params",
]

# Field order used everywhere (dict round trips, stacking and the packed numba layout).
HILL_FIELDS: tuple[str, ...] = (
    "F_max",
    "l_opt",
    "l_SEE0",
    "dW_des",
    "dW_asc",
    "nu_des",
    "nu_asc",
    "A_rel0",
    "B_rel0",
    "S_e",
    "F_e",
    "L_PEE0",
    "nu_PEE",
    "F_PEE",
    "D_SE",
    "R_SE",
    "dU_nll",
    "dU_l",
    "dF_SEE0",
)

# (predicate, description) per field; a value must satisfy the predicate.
_POSITIVE = (lambda x: x > 0, "must be > 0")
_NONNEG = (lambda x: x >= 0, "must be >= 0")
_CHECKS: dict[str, tuple[Any, str]] = {
    "F_max": _POSITIVE,
    "l_opt": _POSITIVE,
    "l_SEE0": _POSITIVE,
    "dW_des": _POSITIVE,
    "dW_asc": _POSITIVE,
    "nu_des": _POSITIVE,
    "nu_asc": _POSITIVE,
    "A_rel0": _POSITIVE,
    "B_rel0": _POSITIVE,
    "S_e": _POSITIVE,
    # F_e >= 1: the eccentric force asymptote F_e * a * F_isom is not below the isometric force.
    "F_e": (lambda x: x >= 1, "must be >= 1 (eccentric force asymptote, in units of a F_isom)"),
    "L_PEE0": _POSITIVE,
    "nu_PEE": _POSITIVE,
    "F_PEE": _NONNEG,
    "D_SE": _NONNEG,
    "R_SE": (lambda x: 0 <= x <= 1, "must lie in [0, 1]"),
    "dU_nll": _POSITIVE,
    "dU_l": _POSITIVE,
    "dF_SEE0": _POSITIVE,
}


def _check_value(name: str, value: Any) -> float:
    """Convert one parameter to float and validate it; raise ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"parameter {name!r} must be a real number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"parameter {name!r} must be finite, got {x!r}")
    pred, msg = _CHECKS[name]
    if not pred(x):
        raise ValueError(f"parameter {name!r} {msg}, got {x!r}")
    return x


def _check_cross(get: Any) -> None:
    """Checks that involve several fields (``get(name)`` returns the value)."""
    if not get("dW_des") + 1.0 - get("L_PEE0") > 0:
        raise ValueError(
            "parameters 'dW_des' and 'L_PEE0' must satisfy dW_des + 1 - L_PEE0 > 0 "
            "(K_PEE normalises F_PEE at l_CE = (1 + dW_des) l_opt)"
        )


class _DerivedMixin:
    """Derived constants; works for floats (HillParams) and arrays (HillParamsArray)."""

    F_max: Any
    l_opt: Any
    l_SEE0: Any
    dW_des: Any
    A_rel0: Any
    B_rel0: Any
    L_PEE0: Any
    nu_PEE: Any
    F_PEE: Any
    D_SE: Any
    dU_nll: Any
    dU_l: Any
    dF_SEE0: Any

    @property
    def l_PEE0(self) -> Any:
        """PEE rest length ``L_PEE0 * l_opt`` [m]."""
        return self.L_PEE0 * self.l_opt

    @property
    def K_PEE(self) -> Any:
        """PEE stiffness factor ``F_PEE F_max / (l_opt (dW_des + 1 - L_PEE0))^nu_PEE``
        [N / m^nu_PEE]."""
        return self.F_PEE * self.F_max / (self.l_opt * (self.dW_des + 1.0 - self.L_PEE0)) ** self.nu_PEE

    @property
    def d_max(self) -> Any:
        """Maximum SDE damping ``D_SE F_max A_rel0 / (l_opt B_rel0)`` [N s/m]."""
        return self.D_SE * self.F_max * self.A_rel0 / (self.l_opt * self.B_rel0)

    @property
    def l_nll(self) -> Any:
        """SEE length at the nonlinear-linear transition ``(1 + dU_nll) l_SEE0`` [m]."""
        return (1.0 + self.dU_nll) * self.l_SEE0

    @property
    def nu_SEE(self) -> Any:
        """Exponent of the nonlinear SEE part ``dU_nll / dU_l`` [-]."""
        return self.dU_nll / self.dU_l

    @property
    def K_nl(self) -> Any:
        """Nonlinear SEE stiffness ``dF_SEE0 / (dU_nll l_SEE0)^nu_SEE`` [N / m^nu_SEE]."""
        return self.dF_SEE0 / (self.dU_nll * self.l_SEE0) ** self.nu_SEE

    @property
    def K_l(self) -> Any:
        """Linear SEE stiffness ``dF_SEE0 / (dU_l l_SEE0)`` [N/m]."""
        return self.dF_SEE0 / (self.dU_l * self.l_SEE0)


@dataclass(frozen=True)
class HillParams(_DerivedMixin):
    """Parameters of one Hill-type muscle-tendon unit (CE + PEE + SEE + SDE).

    Attributes:
        F_max: Maximum isometric CE force [N].
        l_opt: Optimal CE length [m].
        l_SEE0: SEE (tendon) rest length [m].
        dW_des: Width of the force-length bell curve, descending limb [-].
        dW_asc: Width of the force-length bell curve, ascending limb [-].
        nu_des: Exponent of the force-length curve, descending limb [-].
        nu_asc: Exponent of the force-length curve, ascending limb [-].
        A_rel0: Maximum relative Hill constant A_rel [-].
        B_rel0: Maximum relative Hill constant B_rel [1/s].
        S_e: Ratio of eccentric to concentric force-velocity slope at v = 0 [-].
        F_e: Eccentric force asymptote in units of ``a F_isom`` [-].
        L_PEE0: PEE rest length in units of l_opt [-].
        nu_PEE: Exponent of the PEE force [-].
        F_PEE: PEE force (in units of F_max) at ``l_CE = (1 + dW_des) l_opt`` [-].
        D_SE: Dimensionless SDE damping scale [-].
        R_SE: Minimum SDE damping in units of d_max [-].
        dU_nll: Relative SEE stretch at the nonlinear-linear transition [-].
        dU_l: Relative extra SEE stretch in the linear part giving a force increase dF_SEE0 [-].
        dF_SEE0: SEE force at the transition, and its increase over the linear part [N].

    Construct with keywords, with :meth:`from_dict`, or with :func:`mus01` / :func:`standard`.
    Every value is validated on construction (``ValueError`` naming the field).
    """

    F_max: float
    l_opt: float
    l_SEE0: float
    dW_des: float
    dW_asc: float
    nu_des: float
    nu_asc: float
    A_rel0: float
    B_rel0: float
    S_e: float
    F_e: float
    L_PEE0: float
    nu_PEE: float
    F_PEE: float
    D_SE: float
    R_SE: float
    dU_nll: float
    dU_l: float
    dF_SEE0: float

    def __post_init__(self) -> None:
        for name in HILL_FIELDS:
            object.__setattr__(self, name, _check_value(name, getattr(self, name)))
        _check_cross(lambda n: getattr(self, n))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> HillParams:
        """Build from a mapping holding exactly the fields of :data:`HILL_FIELDS`.

        Args:
            d: Mapping from field name to value.

        Returns:
            The validated parameter set.

        Raises:
            ValueError: If fields are missing or unknown, or a value is invalid (the message
                names the fields).
        """
        if not isinstance(d, Mapping):
            raise ValueError(f"expected a mapping of muscle parameters, got {type(d).__name__}")
        missing = [k for k in HILL_FIELDS if k not in d]
        unknown = sorted(str(k) for k in d if k not in HILL_FIELDS)
        problems = []
        if missing:
            problems.append(f"missing field(s): {', '.join(missing)}")
        if unknown:
            problems.append(f"unknown field(s): {', '.join(unknown)}")
        if problems:
            raise ValueError("invalid HillParams dict: " + "; ".join(problems))
        return cls(**{k: d[k] for k in HILL_FIELDS})

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict (round-trips through :meth:`from_dict`)."""
        return {k: getattr(self, k) for k in HILL_FIELDS}

    def replace(self, **changes: Any) -> HillParams:
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class HillParamsArray(_DerivedMixin):
    """Several muscles' parameters stacked into read-only float64 arrays of shape (n_muscles,).

    Build with :func:`stack_params`. Every attribute of :class:`HillParams` exists here as an
    array; the derived constants are arrays too. Model functions given a ``HillParamsArray``
    broadcast over inputs of shape ``(batch..., n_muscles)``.

    Attributes:
        muscles: The stacked :class:`HillParams`, in order.
    """

    muscles: tuple[HillParams, ...]
    F_max: np.ndarray = field(init=False, repr=False)
    l_opt: np.ndarray = field(init=False, repr=False)
    l_SEE0: np.ndarray = field(init=False, repr=False)
    dW_des: np.ndarray = field(init=False, repr=False)
    dW_asc: np.ndarray = field(init=False, repr=False)
    nu_des: np.ndarray = field(init=False, repr=False)
    nu_asc: np.ndarray = field(init=False, repr=False)
    A_rel0: np.ndarray = field(init=False, repr=False)
    B_rel0: np.ndarray = field(init=False, repr=False)
    S_e: np.ndarray = field(init=False, repr=False)
    F_e: np.ndarray = field(init=False, repr=False)
    L_PEE0: np.ndarray = field(init=False, repr=False)
    nu_PEE: np.ndarray = field(init=False, repr=False)
    F_PEE: np.ndarray = field(init=False, repr=False)
    D_SE: np.ndarray = field(init=False, repr=False)
    R_SE: np.ndarray = field(init=False, repr=False)
    dU_nll: np.ndarray = field(init=False, repr=False)
    dU_l: np.ndarray = field(init=False, repr=False)
    dF_SEE0: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        muscles = tuple(self.muscles)
        if not muscles:
            raise ValueError("stack_params needs at least one HillParams")
        for i, m in enumerate(muscles):
            if not isinstance(m, HillParams):
                raise ValueError(f"muscle {i} is a {type(m).__name__}, expected HillParams")
        object.__setattr__(self, "muscles", muscles)
        for name in HILL_FIELDS:
            arr = np.array([getattr(m, name) for m in muscles], dtype=np.float64)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_muscles(self) -> int:
        """Number of stacked muscles."""
        return len(self.muscles)

    def __len__(self) -> int:
        return len(self.muscles)

    def __getitem__(self, i: int) -> HillParams:
        return self.muscles[i]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, HillParamsArray) and self.muscles == other.muscles

    def __hash__(self) -> int:
        return hash(self.muscles)


def stack_params(muscles: Iterable[HillParams] | HillParams) -> HillParamsArray:
    """Stack muscles into a :class:`HillParamsArray` (arrays of shape (n_muscles,)).

    Args:
        muscles: A sequence of :class:`HillParams` (or a single one, giving n_muscles = 1).

    Returns:
        The stacked parameters.
    """
    if isinstance(muscles, HillParams):
        muscles = (muscles,)
    return HillParamsArray(tuple(muscles))


def mus01(**overrides: Any) -> HillParams:
    """The paper-supplement parameter set (``muscle_param_mus01``, Haeufle et al. 2014 ESM).

    Example muscle: F_max = 1420 N, l_opt = 0.092 m, l_SEE0 = 0.172 m, dF_SEE0 = 568 N
    (= 0.4 * 1420 N, a fixed number here: pass ``dF_SEE0`` yourself when changing F_max).

    Args:
        **overrides: Fields to change, e.g. ``mus01(F_max=800.0, dF_SEE0=320.0)``.

    Returns:
        The validated parameter set.
    """
    base = dict(
        F_max=1420.0,
        l_opt=0.092,
        l_SEE0=0.172,
        dW_des=0.35,
        dW_asc=0.35,
        nu_des=1.5,
        nu_asc=3.0,
        A_rel0=0.25,
        B_rel0=2.25,
        S_e=2.0,
        F_e=1.5,
        L_PEE0=0.9,
        nu_PEE=2.5,
        F_PEE=2.0,
        D_SE=0.3,
        R_SE=0.01,
        dU_nll=0.0425,
        dU_l=0.017,
        dF_SEE0=568.0,
    )
    _reject_unknown(overrides)
    base.update(overrides)
    return HillParams(**base)


def standard(F_max: float = 1420.0, l_opt: float = 0.092, l_SEE0: float = 0.182, **overrides: Any) -> HillParams:
    """The later standard parameter set (``Library_mtu_simulink_mtu_standard_parameters``).

    Muscle non-specific shape parameters; ``dF_SEE0 = 0.4 F_max`` unless given in
    ``overrides``. Defaults for the muscle-specific values are the example muscle
    (F_max 1420 N, l_opt 0.092 m, l_SEE0 0.182 m).

    Args:
        F_max: Maximum isometric force [N].
        l_opt: Optimal CE length [m].
        l_SEE0: SEE rest length [m].
        **overrides: Other fields to change.

    Returns:
        The validated parameter set.
    """
    _reject_unknown(overrides)
    F_max = _check_value("F_max", F_max)
    base = dict(
        F_max=F_max,
        l_opt=l_opt,
        l_SEE0=l_SEE0,
        dW_des=0.45,
        dW_asc=0.45,
        nu_des=1.5,
        nu_asc=3.0,
        A_rel0=0.2,
        B_rel0=2.0,
        S_e=2.0,
        F_e=1.5,
        L_PEE0=0.95,
        nu_PEE=2.5,
        F_PEE=2.0,
        D_SE=0.3,
        R_SE=0.01,
        dU_nll=0.0425,
        dU_l=0.017,
        dF_SEE0=0.4 * F_max,
    )
    base.update(overrides)
    return HillParams(**base)


def _reject_unknown(overrides: Mapping[str, Any]) -> None:
    unknown = sorted(k for k in overrides if k not in HILL_FIELDS)
    if unknown:
        raise ValueError(f"unknown HillParams field(s): {', '.join(unknown)}")


@dataclass(frozen=True)
class ActivationParams:
    """Hatze activation dynamics (simplified by Rockenfeller et al. 2015); one set for all muscles.

    ``dgamma/dt = M_H (u - gamma)``, ``a = (a0 + w) / (1 + w)``, ``w = (gamma rho)^nu``,
    ``rho = gamma_c rho0 l_CE/l_opt`` (simplified) or
    ``rho = gamma_c rho0 (k - 1)/(k - l_CE/l_opt) l_CE/l_opt`` (full Hatze form, ``full_hatze``).

    Attributes:
        M_H: Activation rate constant [1/s] (11.3).
        nu: Hatze exponent [-] (3).
        a0: Minimum activation [-] (0.005; the Haeufle2014 OpenSim plugin uses 0.001).
        gamma_c: Calcium concentration scale [mol/l] (1.37e-4).
        rho0: Hatze rho_0 [l/mol] (5.27e4); ``gamma_c * rho0 = 7.22``.
        k: Hatze length constant of the full form [-] (2.9); unused if not ``full_hatze``.
        full_hatze: Use the full length dependence with ``k`` instead of the linear one.
        gamma_min: Lower clamp of gamma [-] (0.01).
        gamma_max: Upper clamp of gamma [-] (1.0).
        a_max: Upper clamp of a [-] (1.0); the lower clamp is ``a0``.
    """

    M_H: float = 11.3
    nu: float = 3.0
    a0: float = 0.005
    gamma_c: float = 1.37e-4
    rho0: float = 5.27e4
    k: float = 2.9
    full_hatze: bool = False
    gamma_min: float = 0.01
    gamma_max: float = 1.0
    a_max: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.full_hatze, (bool, np.bool_)):
            raise ValueError(f"parameter 'full_hatze' must be a bool, got {self.full_hatze!r}")
        object.__setattr__(self, "full_hatze", bool(self.full_hatze))
        for f in fields(self):
            if f.name == "full_hatze":
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"parameter {f.name!r} must be a real number, got {v!r}")
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"parameter {f.name!r} must be finite, got {v!r}")
            object.__setattr__(self, f.name, v)
        for name in ("M_H", "nu", "gamma_c", "rho0"):
            if not getattr(self, name) > 0:
                raise ValueError(f"parameter {name!r} must be > 0, got {getattr(self, name)!r}")
        if not 0 < self.a0 < 1:
            raise ValueError(f"parameter 'a0' must lie in (0, 1), got {self.a0!r}")
        if not self.k > 1:
            raise ValueError(f"parameter 'k' must be > 1, got {self.k!r}")
        if not 0 <= self.gamma_min < self.gamma_max <= 1:
            raise ValueError(
                "parameters 'gamma_min', 'gamma_max' must satisfy 0 <= gamma_min < gamma_max <= 1, "
                f"got {self.gamma_min!r}, {self.gamma_max!r}"
            )
        if not self.a0 < self.a_max <= 1:
            raise ValueError(f"parameter 'a_max' must lie in (a0, 1], got {self.a_max!r}")

    @property
    def rho_opt(self) -> float:
        """``gamma_c * rho0`` (7.22 for the defaults) [-]."""
        return self.gamma_c * self.rho0

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ActivationParams:
        """Build from a mapping; unknown fields raise ValueError, missing ones take defaults."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(str(k) for k in d if k not in names)
        if unknown:
            raise ValueError(f"invalid ActivationParams dict: unknown field(s): {', '.join(unknown)}")
        return cls(**dict(d))

    def to_dict(self) -> dict[str, Any]:
        """Return the parameters as a plain dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
