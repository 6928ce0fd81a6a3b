"""The Hill-type muscle-tendon unit of demoa (Haeufle et al. 2014) driving MuJoCo tendons.

``HillMuscle`` puts one muscle on each tendon of ``BodyModel.tendons``: MuJoCo supplies l_MTC and
its velocity, the muscle state (gamma, l_CE) is integrated here with :mod:`myomorph.muscles`
(RK4 substeps, the force averaged over the physics step), and the force acts through a tendon
actuator. Parameters follow a length rule from each tendon's length range over the joints it
spans; ``ablate`` and ``constant_lever_arms`` give the Fig. 11 variants. The coupling, the step
and integrator choice (a halving test), the parameter rule and the ablations: docs/models.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np

from myomorph.models.base import ASSETS, BodyModel
from myomorph.morphologies import hill_kernels as hk
from myomorph.morphologies._actuators import add_joint_actuator
from myomorph.morphologies.base import Morphology, muscle_info
from myomorph.muscles import (
    HILL_FIELDS,
    ActivationParams,
    HillParams,
    HillParamsArray,
    equilibrium_state,
    mus01,
    stack_params,
    standard,
)
from myomorph.muscles import hill as hill_np
from myomorph.muscles.fast import pack_activation, pack_params
from myomorph.terms import ObsTerm

ABLATIONS = ("fl", "fv", "activation")
_FLAGS = {"fl": hk.ABLATE_FL, "fv": hk.ABLATE_FV, "activation": hk.ABLATE_ACT}

#: Specific tension of the Brown-Loeb muscle (Li & Todorov 2004) [N/m^2] (31.8 N/cm^2).
SPECIFIC_TENSION = 31.8e4

#: Li & Todorov (2004), Table 1: PCSA [cm^2] and the range of normalised fibre length over
#: the joint range, per muscle group (keyed by the arm's tendon names).
MUSCLE_TABLE: dict[str, tuple[float, float, float]] = {
    "SF": (22.0, 0.7, 1.2),  # shoulder flexors
    "SE": (12.0, 0.7, 1.1),  # shoulder extensors
    "EF": (18.0, 0.6, 1.1),  # elbow flexors
    "EE": (14.0, 0.8, 1.24),  # elbow extensors
    "BF": (5.0, 0.6, 1.1),  # biarticular flexors
    "BE": (10.0, 0.85, 1.2),  # biarticular extensors
}

#: Normalised fibre length range over the joint range for muscles not in MUSCLE_TABLE.
DEFAULT_FIBRE_RANGE = (0.7, 1.15)

#: Smallest tendon share ``l_SEE0 / L_mid`` of the default length rule (module docstring).
TENDON_SHARE = 0.4

#: Largest muscle substep [s] chosen by default (3 RK4 substeps per 1 ms); see the module docstring.
DEFAULT_SUBSTEP = 3.5e-4

_BASES = {"mus01": mus01, "standard": standard}


def hill_test_arm(frame_skip: int = 10) -> BodyModel:
    """The test arm of this module: ArmMuJoCo's links with six wrapped spatial tendons.

    ``models/assets/hill_test_arm.xml``: tendons SF, SE, EF, EE, BF, BE, 1 ms physics step,
    control every ``frame_skip`` steps (default 10 ms), hand site and goal as in ArmMuJoCo.
    """
    return BodyModel(
        xml_path=ASSETS / "hill_test_arm.xml",
        joints=("shoulder", "elbow"),
        sites={"hand": "hand"},
        tendons=("SF", "SE", "EF", "EE", "BF", "BE"),
        frame_skip=frame_skip,
    )


def tendon_jacobian(model: mujoco.MjModel, data: mujoco.MjData, tendons, dofs) -> np.ndarray:
    """Dense ``d l_ten / d q`` (rows: tendons, columns: dofs) from MuJoCo's sparse ``ten_J``."""
    J = np.zeros((len(tendons), model.nv))
    for r, t in enumerate(tendons):
        a, n = model.ten_J_rowadr[t], model.ten_J_rownnz[t]
        J[r, model.ten_J_colind[a : a + n]] = data.ten_J[a : a + n]
    return J[:, dofs]


def spanned_joints(model: mujoco.MjModel, tendon: int, joints: Sequence[str]) -> tuple[str, ...]:
    """The joints of ``joints`` that a tendon spans (whose motion can change its length).

    A spatial tendon's path runs through sites and wrapping geoms on several bodies; a joint
    changes the path's length only if it moves some of those bodies relative to the others,
    i.e. its body's subtree holds some but not all of them. A fixed tendon spans its joints.
    """
    adr, num = model.tendon_adr[tendon], model.tendon_num[tendon]
    bodies, direct = set(), set()
    for w in range(adr, adr + num):
        kind, obj = model.wrap_type[w], model.wrap_objid[w]
        if kind == mujoco.mjtWrap.mjWRAP_JOINT:
            direct.add(int(obj))
        elif kind == mujoco.mjtWrap.mjWRAP_SITE:
            bodies.add(int(model.site_bodyid[obj]))
        elif kind in (mujoco.mjtWrap.mjWRAP_SPHERE, mujoco.mjtWrap.mjWRAP_CYLINDER):
            bodies.add(int(model.geom_bodyid[obj]))

    def ancestors(b: int) -> set[int]:
        out = {b}
        while b:
            b = int(model.body_parentid[b])
            out.add(b)
        return out

    lineage = [ancestors(b) for b in bodies]
    out = []
    for name in joints:
        j = model.joint(name)
        inside = sum(int(j.bodyid[0]) in chain for chain in lineage)
        if j.id in direct or 0 < inside < len(lineage):
            out.append(name)
    return tuple(out)


def tendon_length_ranges(
    model: mujoco.MjModel, tendons: Sequence[int], joints: Sequence[str], grid: int = 25
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tendon lengths ``(L_min, L_max, L_rest)`` over a grid of the ranges of the joints each
    tendon spans (:func:`spanned_joints`), so the cost grows with the joints a tendon crosses,
    not with the body's joint count (about ``grid^2`` samples for a tendon crossing 1-2 joints).

    Other joints stay at qpos0; ``L_rest`` is the length at qpos0.

    Raises:
        ValueError: if a spanned joint has no finite range.
    """
    data = mujoco.MjData(model)
    tid = np.asarray(tendons, dtype=int)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_tendon(model, data)
    rest = data.ten_length[tid].copy()
    lmin, lmax = rest.copy(), rest.copy()
    groups: dict[tuple[str, ...], list[int]] = {}
    for k, t in enumerate(tid):
        groups.setdefault(spanned_joints(model, int(t), joints), []).append(k)
    qpos0 = data.qpos.copy()
    for span, members in groups.items():
        adrs, axes = [], []
        points = max(3, int(round(grid ** (2.0 / max(len(span), 2)))))  # about grid^2 samples
        for name in span:
            j = model.joint(name)
            lo, hi = model.jnt_range[j.id]
            if not (model.jnt_limited[j.id] and hi > lo):
                raise ValueError(f"hill: joint {name!r} has no finite range to take tendon length ranges over")
            adrs.append(j.qposadr[0])
            axes.append(np.linspace(lo, hi, points))
        rows = tid[members]
        data.qpos[:] = qpos0
        for q in np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(span)):
            data.qpos[adrs] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_tendon(model, data)
            lmin[members] = np.minimum(lmin[members], data.ten_length[rows])
            lmax[members] = np.maximum(lmax[members], data.ten_length[rows])
    return lmin, lmax, rest


def _check_overrides(name: str, value: Any) -> HillParams | dict[str, Any]:
    """Validate one muscle's entry of ``params`` as early as possible (ValueError names it)."""
    if isinstance(value, HillParams):
        return value
    if not isinstance(value, Mapping):
        raise ValueError(f"hill: params[{name!r}] must be a HillParams or a mapping of fields, got {value!r}")
    unknown = sorted(str(k) for k in value if k not in HILL_FIELDS)
    if unknown:
        raise ValueError(f"hill: muscle {name!r}: unknown parameter field(s): {', '.join(unknown)}")
    try:  # validate the given values (the others are placeholders here)
        mus01(**dict(value))
    except ValueError as err:
        raise ValueError(f"hill: muscle {name!r}: {err}") from None
    return dict(value)


def muscle_parameters(
    names: Sequence[str],
    L_min,
    L_max,
    overrides: Mapping[str, Any] | None = None,
    base: str = "mus01",
    *,
    L_rest=None,
    rest_slack: float | None = None,
) -> HillParamsArray:
    """Per-muscle parameters by the rule of the module docstring, with overrides.

    Args:
        names: muscle (tendon) names, in order.
        L_min, L_max: tendon length range of each muscle over the joint ranges [m].
        overrides: per muscle a :class:`HillParams` (taken as is) or a mapping of fields.
        base: shape parameter set, ``"mus01"`` (paper supplement) or ``"standard"``.
        L_rest: tendon length of each muscle at the rest posture [m] (needed with ``rest_slack``).
        rest_slack: if given, the relaxed-posture rule (docs/models.md): a muscle whose fibre
            at the rest posture, ``(L_rest - l_SEE0) / l_opt``, lies above
            ``L_PEE0 - rest_slack`` gets ``L_PEE0 = fibre + rest_slack`` and ``F_PEE`` scaled
            so that its PEE stiffness ``K_PEE`` is the base set's (the same passive curve,
            shifted to start ``rest_slack`` l_opt beyond the rest posture). Fields given in
            ``overrides`` win.

    Raises:
        ValueError: naming the muscle and field (missing F_max, invalid values, a tendon whose
            length does not change).
    """
    if base not in _BASES:
        raise ValueError(f"hill: unknown base parameter set {base!r}; choose from {sorted(_BASES)}")
    overrides = dict(overrides or {})
    out = []
    for i, name in enumerate(names):
        given = overrides.get(name, {})
        if isinstance(given, HillParams):
            out.append(given)
            continue
        given = dict(given)
        pcsa, r_lo, r_hi = MUSCLE_TABLE.get(name, (None, *DEFAULT_FIBRE_RANGE))
        fields: dict[str, Any] = {}
        if "F_max" not in given and pcsa is None:
            missing = ["F_max"] + [k for k in ("l_opt", "l_SEE0") if k not in given]
            raise ValueError(
                f"hill: muscle {name!r}: missing field(s) {', '.join(missing)} (no published value "
                f"for this tendon name; known: {sorted(MUSCLE_TABLE)})"
            )
        F_max = given.get("F_max", pcsa * 1e-4 * SPECIFIC_TENSION if pcsa is not None else None)
        fields["F_max"] = F_max
        if "l_opt" not in given or "l_SEE0" not in given:
            span, mid, c = float(L_max[i] - L_min[i]), 0.5 * float(L_max[i] + L_min[i]), 0.5 * (r_lo + r_hi)
            if not span > 0 and "l_opt" not in given:
                raise ValueError(
                    f"hill: muscle {name!r}: its tendon length does not change over the joint "
                    "ranges; pass l_opt and l_SEE0 in params"
                )
            l_opt = given.get("l_opt", min(span / (r_hi - r_lo), (1.0 - TENDON_SHARE) * mid / c))
            fields["l_opt"], fields["l_SEE0"] = l_opt, given.get("l_SEE0", mid - c * l_opt)
        fields.update(given)
        if "dF_SEE0" not in given:
            fields["dF_SEE0"] = 0.4 * fields["F_max"]
        if rest_slack is not None and not {"L_PEE0", "F_PEE"} & set(given):
            fields.update(_slack_pee(name, float(L_rest[i]), fields, base, float(rest_slack)))
        try:
            out.append(_BASES[base](**fields))
        except ValueError as err:
            raise ValueError(f"hill: muscle {name!r}: {err}") from None
    return stack_params(out)


def _slack_pee(name: str, L_rest: float, fields: Mapping[str, Any], base: str, margin: float) -> dict[str, float]:
    """``L_PEE0``, ``F_PEE`` of the relaxed-posture rule for one muscle (:func:`muscle_parameters`)."""
    shape = _BASES[base](**dict(fields))
    fibre = (L_rest - shape.l_SEE0) / shape.l_opt
    if fibre + margin <= shape.L_PEE0:
        return {}
    L0 = fibre + margin
    top = 1.0 + shape.dW_des  # where F_PEE is the PEE force in units of F_max
    if not L0 < top:
        raise ValueError(
            f"hill: muscle {name!r}: its fibre at the rest posture ({fibre:.3f} l_opt) plus rest_slack "
            f"({margin}) reaches 1 + dW_des = {top:.3f}; shorten the fibre (l_SEE0) or lower rest_slack"
        )
    return {"L_PEE0": L0, "F_PEE": shape.F_PEE * ((top - L0) / (top - shape.L_PEE0)) ** shape.nu_PEE}


class HillMuscle(Morphology):
    """Hill-type muscles (demoa) along the body's spatial tendons, stepped from Python.

    Action: stimulation u in [0, 1] per muscle (tendon order). Observation terms (as the
    MuJoCo-style muscle's): ``muscle_length`` (l_CE, m), ``muscle_velocity`` (dl_CE/dt, m/s),
    ``muscle_force`` (F_MTU, N, >= 0 when pulling), ``muscle_activation`` (a). ``actuator_info``
    adds ``joint_torque`` (per joint, from ``qfrc_actuator``) and ``activation``, ``length``,
    ``velocity``, ``force`` per muscle.

    Args:
        params: per-muscle overrides, ``{tendon name: HillParams | {field: value}}``.
        base: shape parameter set, ``"mus01"`` (default) or ``"standard"``.
        act_params: :class:`~myomorph.muscles.ActivationParams` (or a mapping of its fields).
        initial_stimulation: u and gamma at reset (default 0.01 = gamma_min).
        method: muscle integrator, ``"rk4"`` (default) or ``"euler"``.
        n_substeps: muscle substeps per physics step; default ``ceil(dt / DEFAULT_SUBSTEP)``.
        ablate: any of ``"fl"``, ``"fv"``, ``"activation"``.
        constant_lever_arms: freeze the moment arms at the initial posture.
        grid: joint-angle samples per joint (two joints) for the tendon length ranges.
        coupling: ``"average"`` (default): apply the muscle force averaged over each physics
            step; ``"start"``: apply F_MTU at the start of the step (``ctrl = -F_MTU``; first
            order, see the module docstring).
        rest_slack: the relaxed-posture rule (:func:`muscle_parameters`): every PEE starts at
            least this far (in l_opt) beyond the muscle's fibre length at the rest posture
            (the model's qpos0), so that the relaxed body is not lifted by passive force.
            Default None (the base set's PEE). ArmHill's muscle envs use 0.05.

    After the env is built, ``params`` holds the resolved :class:`~myomorph.muscles.HillParamsArray`,
    ``parameter_table()`` the per-muscle numbers and ``state`` the muscle state (gamma, l_CE).
    """

    name = "hill"
    python_step = True

    def __init__(
        self,
        params: Mapping[str, Any] | None = None,
        *,
        base: str = "mus01",
        act_params: ActivationParams | Mapping[str, Any] | None = None,
        initial_stimulation: float = 0.01,
        method: str = "rk4",
        n_substeps: int | None = None,
        ablate: Sequence[str] = (),
        constant_lever_arms: bool = False,
        grid: int = 25,
        coupling: str = "average",
        rest_slack: float | None = None,
    ) -> None:
        super().__init__()
        if rest_slack is not None and not (isinstance(rest_slack, (int, float)) and 0.0 <= rest_slack < 1.0):
            raise ValueError(
                f"hill: rest_slack must be None or a number in [0, 1) (units of l_opt), got {rest_slack!r}"
            )
        self.rest_slack = None if rest_slack is None else float(rest_slack)
        if params is not None and not isinstance(params, Mapping):
            raise ValueError(f"hill: params must map tendon names to parameters, got {type(params).__name__}")
        self._overrides = {str(k): _check_overrides(str(k), v) for k, v in (params or {}).items()}
        if base not in _BASES:
            raise ValueError(f"hill: unknown base parameter set {base!r}; choose from {sorted(_BASES)}")
        self.base = base
        if act_params is None:
            act_params = ActivationParams()
        elif isinstance(act_params, Mapping):
            act_params = ActivationParams.from_dict(act_params)
        elif not isinstance(act_params, ActivationParams):
            raise ValueError(f"hill: act_params must be ActivationParams or a mapping, got {act_params!r}")
        self.act_params = act_params
        u0 = float(initial_stimulation)
        if not 0.0 <= u0 <= 1.0:
            raise ValueError(f"hill: initial_stimulation must lie in [0, 1], got {initial_stimulation!r}")
        self.initial_stimulation = u0
        if method not in ("rk4", "euler"):
            raise ValueError(f"hill: method must be 'rk4' or 'euler', got {method!r}")
        self.method = method
        if n_substeps is not None and (
            isinstance(n_substeps, bool) or not isinstance(n_substeps, (int, np.integer)) or n_substeps < 1
        ):
            raise ValueError(f"hill: n_substeps must be a positive integer, got {n_substeps!r}")
        self._n_substeps_arg = n_substeps
        if isinstance(ablate, str):
            ablate = (ablate,)
        bad = sorted(set(ablate) - set(ABLATIONS))
        if bad:
            raise ValueError(f"hill: unknown ablation(s) {bad}; choose from {list(ABLATIONS)}")
        self.ablate = tuple(a for a in ABLATIONS if a in ablate)
        self.flags = sum(_FLAGS[a] for a in self.ablate)
        self.constant_lever_arms = bool(constant_lever_arms)
        if not (isinstance(grid, (int, np.integer)) and grid >= 3):
            raise ValueError(f"hill: grid must be an integer >= 3, got {grid!r}")
        self.grid = int(grid)
        if coupling not in ("average", "start"):
            raise ValueError(f"hill: coupling must be 'average' or 'start', got {coupling!r}")
        self.coupling = coupling
        self._tendons: tuple[str, ...] = ()
        self.params: HillParamsArray | None = None
        self.length_ranges: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.n_substeps = 1

    # --- construction ------------------------------------------------------------------------
    @property
    def muscle_names(self) -> tuple[str, ...]:
        """The muscles, one per tendon, in action order."""
        return self._tendons

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        self._set_joints(body)
        if not body.tendons:
            raise ValueError(f"hill: body model {body.xml_path.name} names no tendons to put muscles on")
        for t in body.tendons:
            if spec.tendon(t) is None:
                raise ValueError(f"hill: model {body.xml_path.name} has no tendon {t!r}")
        unknown = sorted(set(self._overrides) - set(body.tendons))
        if unknown:
            raise ValueError(f"hill: params for unknown muscle(s) {unknown}; the tendons are {list(body.tendons)}")
        self._tendons = tuple(body.tendons)
        if self.constant_lever_arms:
            for joint, name in zip(self._joints, self.actuator_names()):
                add_joint_actuator(spec, name=name, joint=joint, gear=1.0)
            return
        for t in self._tendons:
            act = spec.add_actuator()
            act.name = t
            act.trntype = mujoco.mjtTrn.mjTRN_TENDON
            act.target = t
            act.gear = [1.0, 0, 0, 0, 0, 0]
            act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            act.gainprm = [1.0] + [0.0] * 9
            act.biastype = mujoco.mjtBias.mjBIAS_NONE
            act.biasprm = [0.0] * 10
            act.dyntype = mujoco.mjtDyn.mjDYN_NONE
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE

    def actuator_names(self) -> list[str]:
        if self.constant_lever_arms:
            return [f"{j}_hill_torque" for j in self._joints]
        return list(self._tendons)

    def command_names(self) -> list[str]:
        """The muscles (one stimulation each), also with constant lever arms (joint actuators)."""
        return list(self._tendons)

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        super().bind(model, data)
        n = len(self._tendons)
        self._tid = np.array([model.tendon(t).id for t in self._tendons], dtype=np.int64)
        self._aid = np.array([model.actuator(a).id for a in self.actuator_names()], dtype=np.int64)
        self._qadr = np.array([model.joint(j).qposadr[0] for j in self._joints], dtype=np.int64)
        self._dadr = np.array([model.joint(j).dofadr[0] for j in self._joints], dtype=np.int64)
        try:
            self.length_ranges = tendon_length_ranges(model, self._tid, self._joints, self.grid)
        except ValueError:
            if not all(
                isinstance(v, HillParams) or {"l_opt", "l_SEE0"} <= set(v)
                for v in (self._overrides.get(t, {}) for t in self._tendons)
            ):
                raise
            self.length_ranges = None
        lmin, lmax, lrest = self.length_ranges if self.length_ranges else (np.zeros(n),) * 3
        if self.rest_slack is not None and self.length_ranges is None:
            raise ValueError("hill: rest_slack needs the tendon length ranges (joints with finite ranges)")
        self.params = muscle_parameters(
            self._tendons, lmin, lmax, self._overrides, self.base, L_rest=lrest, rest_slack=self.rest_slack
        )
        if self.flags & hk.ABLATE_FV and np.any((self.params.D_SE <= 0) | (self.params.R_SE <= 0)):
            raise ValueError("hill: ablate 'fv' needs D_SE > 0 and R_SE > 0 (the damper sets the CE velocity)")
        self._P = pack_params(self.params)
        self._act = pack_activation(self.act_params)
        dt = model.opt.timestep
        if self._n_substeps_arg is None:
            self.n_substeps = max(1, math.ceil(dt / DEFAULT_SUBSTEP * (1.0 - 1e-12)))
        else:
            self.n_substeps = int(self._n_substeps_arg)
        self._method = {"euler": 0, "rk4": 1}[self.method]
        self._dt = dt
        # batch-of-one buffers for the kernels (hill_kernels.step_kernel); the typed lists hold
        # views into data, whose arrays never move
        self._S = np.zeros((2, 2, 1, n))
        self._W = np.zeros((7, 1, n))
        self._cur = 0
        self._ctrls = hk.typed_views([data.ctrl])
        if self.constant_lever_arms:
            self._Qs, self._QVs = hk.typed_views([data.qpos]), hk.typed_views([data.qvel])
            nj = len(self._joints)
            self._R0, self._l0, self._q0 = np.zeros((1, n, nj)), np.zeros((1, n)), np.zeros((1, nj))
        else:
            self._Ls, self._DLs = hk.typed_views([data.ten_length]), hk.typed_views([data.ten_velocity])
        self._pending = False
        self._need_init = True

    _RUNTIME = ("_ctrls", "_Ls", "_DLs", "_Qs", "_QVs", "_memo")

    def __getstate__(self) -> dict[str, Any]:
        # the typed lists of views into an MjData do not pickle; bind() makes them again
        return {k: v for k, v in self.__dict__.items() if k not in self._RUNTIME}

    # --- action and state -------------------------------------------------------------------
    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self._tendons)
        return np.zeros(n), np.ones(n)

    def apply_action(self, model, data, action) -> None:
        self._W[0, 0] = action
        self._pending = False

    def reset(self, model, data) -> None:
        self._W[0] = self.initial_stimulation
        self._S[self._cur, 0] = min(max(self.initial_stimulation, self.act_params.gamma_min), self.act_params.gamma_max)
        self._pending = False
        self._need_init = True  # equilibrium at the posture the task sets: at the first force update

    def _refresh(self, model, data) -> None:
        """MuJoCo's position and velocity stages for the current state (ten_length, ten_velocity)."""
        mujoco.mj_fwdPosition(model, data)
        mujoco.mj_fwdVelocity(model, data)

    def _initialize(self, model, data) -> None:
        self._refresh(model, data)
        l_mtc = data.ten_length[self._tid].copy()
        if self.constant_lever_arms:
            self._l0[0] = l_mtc
            self._q0[0] = data.qpos[self._qadr]
            self._R0[0] = tendon_jacobian(model, data, self._tid, self._dadr)
        c = self._cur
        self._S[c, 1, 0] = self._remembered_equilibrium(l_mtc, self._S[c, 0, 0], self._W[0, 0])
        self._need_init = False

    def _remembered_equilibrium(self, l_mtc: np.ndarray, gamma: np.ndarray, u: np.ndarray) -> np.ndarray:
        """:meth:`equilibrium_l_ce`, remembered for the last few inputs (exact bytes) of these
        parameters: resets to the same posture (every ``simulate`` of a batch simulator resets
        its env) then skip the bisection, about 2 ms, the largest part of a reset."""
        memo = self.__dict__.get("_memo")
        if memo is None or memo[0] is not self.params or memo[1] is not self.act_params or memo[2] != self.flags:
            memo = self._memo = (self.params, self.act_params, self.flags, {})
        key = tuple(np.asarray(a, dtype=np.float64).tobytes() for a in (l_mtc, gamma, u))
        x = memo[3].get(key)
        if x is None:
            x = self.equilibrium_l_ce(l_mtc, gamma, u)
            if len(memo[3]) >= 8:
                del memo[3][next(iter(memo[3]))]  # the oldest
            memo[3][key] = x
        return x.copy()

    def equilibrium_l_ce(self, l_mtc: np.ndarray, gamma: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Static equilibrium CE length (v = 0, dl_MTC = 0) of this morphology's muscles.

        The ablations change the static balance ``F_SEE = a F_isom F_max + F_PEE`` where they
        touch it (``fl``: F_isom = 1; ``activation``: a = u); ``fv`` does not (v = 0).
        """
        if not self.flags & (hk.ABLATE_FL | hk.ABLATE_ACT):
            x = equilibrium_state(l_mtc, gamma, self.params, self.act_params, on_failure="nan")[1]
        else:
            x = _bisect_equilibrium(l_mtc, gamma, u, self.params, self.act_params, self.flags)
        if not np.all(np.isfinite(x)):
            bad = [t for t, ok in zip(self._tendons, np.isfinite(x)) if not ok]
            raise ValueError(
                f"hill: no static equilibrium for muscle(s) {bad} at the initial posture "
                "(tendon slack even at l_CE = 0: l_MTC <= l_SEE0)"
            )
        return x

    def update_forces(self, model, data) -> None:
        if self._need_init:
            self._initialize(model, data)
        args = (
            self._S,
            self._W,
            self._cur,
            self._dt,
            self.n_substeps,
            self._method,
            self.flags,
            self.coupling == "average",
            self._P,
            self._act,
        )
        if self.constant_lever_arms:
            hk.lever_step(
                self._Qs, self._QVs, self._ctrls, self._qadr, self._dadr, self._aid, self._R0, self._l0, self._q0, *args
            )
        else:
            self._refresh(model, data)
            hk.tendon_step(self._Ls, self._DLs, self._ctrls, self._tid, self._aid, *args)
        self._pending = True

    def after_physics_step(self, model, data) -> None:
        if not self._pending:
            raise RuntimeError("hill: after_physics_step without update_forces before the physics step")
        self._cur = 1 - self._cur
        self._pending = False

    has_batch_kernel = True

    def batch_kernel(self, datas) -> hk.HillBatchKernel:
        return hk.HillBatchKernel(self, datas)

    def get_state(self) -> np.ndarray:
        c = self._cur
        parts = [self._W[0, 0], self._S[c, 0, 0], self._S[c, 1, 0], [float(self._need_init)]]
        if self.constant_lever_arms:
            parts += [self._R0.ravel(), self._l0[0], self._q0[0]]
        return np.concatenate([np.asarray(p, dtype=float) for p in parts])

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=float)
        n, nj = len(self._tendons), len(self._joints)
        size = 3 * n + 1 + (n * nj + n + nj if self.constant_lever_arms else 0)
        if state.shape != (size,):
            raise ValueError(f"hill: state must have shape ({size},), got {state.shape}")
        c = self._cur
        self._W[0, 0], self._S[c, 0, 0], self._S[c, 1, 0] = state[:n], state[n : 2 * n], state[2 * n : 3 * n]
        self._need_init = bool(state[3 * n])
        if self.constant_lever_arms:
            o = 3 * n + 1
            self._R0[0] = state[o : o + n * nj].reshape(n, nj)
            self._l0[0] = state[o + n * nj : o + n * nj + n]
            self._q0[0] = state[o + n * nj + n :]
        self._pending = False

    # --- outputs ----------------------------------------------------------------------------
    def obs_terms(self) -> list[ObsTerm]:
        n = len(self._tendons)
        return [ObsTerm(t, n) for t in ("muscle_length", "muscle_velocity", "muscle_force", "muscle_activation")]

    def observe(self, model, data) -> list[np.ndarray]:
        # values of the state data holds: update_forces ran just before (the env's _forward)
        return [self._S[self._cur, 1, 0], self._W[4, 0], self._W[3, 0], self._W[5, 0]]

    def actuator_info(self, model, data, block) -> dict[str, np.ndarray]:
        return muscle_info(self.joint_torque(model, data), block, len(self._tendons))

    @property
    def state(self) -> np.ndarray:
        """The muscle state, shape (2, n_muscles): gamma, l_CE (a copy)."""
        return self._S[self._cur, :, 0].copy()

    def mtu_state(self, l_mtc: np.ndarray, dl_mtc: np.ndarray) -> hill_np.MTUState:
        """All element forces (NumPy reference) at the current muscle state and the given MTC
        length and velocity (default model only: no ablations)."""
        g, x = self._S[self._cur, :, 0]
        a = hill_np.activation(g, x, self.params, self.act_params)
        return hill_np.contraction(l_mtc, dl_mtc, a, x, self.params)

    def parameter_table(self) -> list[dict[str, float]]:
        """Per muscle: F_max, l_opt, l_SEE0, the tendon length range and the rest-posture
        fibre length ``(L_rest - l_SEE0) / l_opt`` (inextensible tendon)."""
        rows = []
        for i, name in enumerate(self._tendons):
            p = self.params[i]
            row = {"muscle": name, "F_max": p.F_max, "l_opt": p.l_opt, "l_SEE0": p.l_SEE0}
            if self.length_ranges is not None:
                lmin, lmax, rest = (r[i] for r in self.length_ranges)
                row.update(L_min=lmin, L_max=lmax, L_rest=rest, rest_fibre=(rest - p.l_SEE0) / p.l_opt)
            rows.append(row)
        return rows


def _bisect_equilibrium(l_mtc, gamma, u, params, act, flags, iters: int = 200) -> np.ndarray:
    """Static equilibrium with the ``fl`` / ``activation`` ablations, by bisection on [0, l_MTC]."""
    l_mtc = np.asarray(l_mtc, dtype=float)

    def resid(x):
        if flags & hk.ABLATE_ACT:
            a = np.clip(np.clip(u, 0.0, 1.0), act.a0, act.a_max)
        else:
            a = hill_np.activation(gamma, x, params, act)
        fi = 1.0 if flags & hk.ABLATE_FL else hill_np.F_isom(x, params)
        return hill_np.F_SEE(l_mtc, x, params) - a * fi * params.F_max - hill_np.F_PEE(x, params)

    lo, hi = np.zeros_like(l_mtc), np.maximum(l_mtc, 0.0)
    ok = (resid(lo) > 0) & (resid(hi) <= 0)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        right = resid(mid) > 0
        lo, hi = np.where(right, mid, lo), np.where(right, hi, mid)
        if np.all(hi - lo <= 1e-12):
            break
    return np.where(ok, 0.5 * (lo + hi), np.nan)


__all__ = [
    "ABLATIONS",
    "DEFAULT_FIBRE_RANGE",
    "DEFAULT_SUBSTEP",
    "HillMuscle",
    "TENDON_SHARE",
    "MUSCLE_TABLE",
    "SPECIFIC_TENSION",
    "hill_test_arm",
    "muscle_parameters",
    "spanned_joints",
    "tendon_jacobian",
    "tendon_length_ranges",
]
