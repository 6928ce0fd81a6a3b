"""The paper's MuJoCo-style muscle pair (Suppl. A.1): two antagonistic muscles per hinge joint.

Fibre length is linear in the joint angle (no tendon): for joint angle phi,

    l_i = m_i phi + l_ref_i,   dl_i = m_i dphi,
    m_1 = (l_max - l_min) / (phi_max - phi_min + eps),   l_ref_1 = l_min - m_1 phi_min,
    m_2 = (l_max - l_min) / (phi_min - phi_max + eps),   l_ref_2 = l_min - m_2 phi_max,
    da/dt = (u - a) / dt_a,
    F_i = F_max (FL(l_i) FV(dl_i / vmax) a_i + FP(l_i)),   tau = -(m_1 F_1 + m_2 F_2).

Muscle 1 (``<joint>_neg``, m_1 > 0) pulls the joint toward negative angles, muscle 2
(``<joint>_pos``) toward positive angles; the action vector lists them joint by joint.

The native implementation (:class:`Muscle`) is one MuJoCo ``general`` actuator per muscle with
filter dynamics and muscle gain and bias (gear m_i, operating range (l_min, l_max), length range
chosen so MuJoCo's normalised length equals l_i): no Python runs per physics step. The reference
implementation (:mod:`myomorph.morphologies.muscle_reference`) evaluates the equations above in
NumPy and carries the ablation switches.

Defaults follow the paper's released code for the arm, where the two sources differ:
phi range +-0.5 * 3.14 (paper text: +-pi/2), eps 0.001 (paper text: 0.01), normalised velocity
V = dl / vmax with vmax 0.5 (the paper text writes FV(v_scale dl) with v_scale 0.5, i.e.
vmax = 2). F_max 295 N (arm), 5000 N (biped). Curve shape parameters are MuJoCo's defaults.

Geometry and strength may differ per joint: ``per_joint={"knee": {"f_max": 4000.0}}`` overrides
any of :data:`PER_JOINT_FIELDS` for one joint. ``eps_numerator=True`` adds eps to the numerator of
m_i too (the released Biped code: m = (l_max - l_min + eps) / (phi_max - phi_min + eps)), and
``actearly=True`` makes the force use the activation at the end of the physics step (MuJoCo's
``actearly``), closer to the released Biped's activation advanced inside the force callback.
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass, fields

import mujoco
import numpy as np

from myomorph.checks import number
from myomorph.models.base import BodyModel
from myomorph.morphologies._actuators import add_joint_actuator
from myomorph.morphologies.base import Morphology, check_positive, fast_index, muscle_info
from myomorph.terms import ObsTerm


@dataclass(frozen=True)
class MuscleParams:
    """Parameters of the MuJoCo-style muscle pair, shared by every joint.

    Attributes:
        f_max: maximum isometric force F_max in N.
        phi_min, phi_max: joint angles (rad) mapped to fibre lengths l_min and l_max.
        l_min, l_max: normalised fibre length range over the joint range (MuJoCo's ``range``).
        eps: keeps m_i finite (paper: 0.01; released code: 0.001).
        vmax: velocity scale; normalised velocity V = dl / vmax.
        dt_a: activation time constant in s.
        fl_lmin, fl_lmax: where the force-length curve reaches zero (MuJoCo's lmin, lmax).
        fpmax: passive force at lmax, relative to F_max.
        fvmax: force-velocity factor at full lengthening.
        eps_numerator: add eps to the numerator of m_i as well (released Biped code).
        actearly: the force uses the activation at the end of the physics step.
    """

    f_max: float = 295.0
    phi_min: float = -0.5 * 3.14
    phi_max: float = 0.5 * 3.14
    l_min: float = 0.75
    l_max: float = 1.05
    eps: float = 0.001
    vmax: float = 0.5
    dt_a: float = 0.01
    fl_lmin: float = 0.5
    fl_lmax: float = 1.6
    fpmax: float = 1.3
    fvmax: float = 1.2
    eps_numerator: bool = False
    actearly: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type == "bool":
                if not isinstance(value, bool):
                    raise ValueError(f"muscle: {f.name} must be True or False, got {value!r}")
            else:
                object.__setattr__(self, f.name, number("muscle", f.name, value))
        check_positive("muscle", f_max=self.f_max, vmax=self.vmax, dt_a=self.dt_a, eps=self.eps, fpmax=self.fpmax)
        if not self.phi_max > self.phi_min:
            raise ValueError(f"muscle: phi_max ({self.phi_max}) must exceed phi_min ({self.phi_min})")
        if not self.l_max > self.l_min > 0:
            raise ValueError(f"muscle: need l_max > l_min > 0, got l_min={self.l_min}, l_max={self.l_max}")
        if not self.fl_lmax > 1.0 > self.fl_lmin:
            raise ValueError("muscle: need fl_lmin < 1 < fl_lmax (the optimum length is 1)")
        if not self.fvmax > 1.0:
            raise ValueError(f"muscle: fvmax must exceed 1, got {self.fvmax}")

    @classmethod
    def from_kwargs(cls, **kwargs) -> "MuscleParams":
        """Build from keyword arguments, rejecting unknown names with a clear error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"muscle: unknown parameter(s) {unknown}; known: {sorted(known)}")
        return cls(**kwargs)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def geometry(self) -> tuple[np.ndarray, np.ndarray]:
        """Moment arms (m_1, m_2) and reference lengths (l_ref_1, l_ref_2) of a joint's pair."""
        dl = self.l_max - self.l_min + (self.eps if self.eps_numerator else 0.0)
        m1 = dl / (self.phi_max - self.phi_min + self.eps)
        m2 = dl / (self.phi_min - self.phi_max + self.eps)
        return np.array([m1, m2]), np.array([self.l_min - m1 * self.phi_min, self.l_min - m2 * self.phi_max])


#: The fields of :class:`MuscleParams` that ``per_joint`` may set for one joint.
PER_JOINT_FIELDS = ("f_max", "phi_min", "phi_max", "l_min", "l_max", "eps", "vmax", "eps_numerator", "actearly")


def _check_per_joint(per_joint: dict) -> dict[str, dict]:
    """Validate ``per_joint`` (joint -> field overrides) by building each joint's parameters."""
    if not isinstance(per_joint, dict):
        raise ValueError(f"muscle: per_joint must map joint names to parameter tables, got {per_joint!r}")
    out = {}
    for joint, values in per_joint.items():
        if not isinstance(values, dict):
            raise ValueError(f"muscle: per_joint[{joint!r}] must be a table of parameters, got {values!r}")
        bad = sorted(set(values) - set(PER_JOINT_FIELDS))
        if bad:
            raise ValueError(
                f"muscle: per_joint[{joint!r}]: unknown or shared-only field(s) {bad}; "
                f"per joint: {list(PER_JOINT_FIELDS)}"
            )
        MuscleParams(**values)  # validates the values (raises naming the field)
        out[joint] = dict(values)
    return out


class MusclePair(Morphology):
    """What the native and reference muscle share: parameters, geometry, names, observations.

    Observation terms (paper Table 6): muscle lengths (normalised l_i), velocities (dl_i, per s),
    forces (F_i, N, positive when pulling) and activations.
    """

    name = "muscle"
    reads_tendons = False  # MuJoCo muscle actuators at the joints

    def __init__(self, per_joint: dict[str, dict[str, float]] | None = None, **params: float) -> None:
        super().__init__()
        self.params = MuscleParams.from_kwargs(**params)
        self._per_joint = _check_per_joint(per_joint or {})
        self.joint_params: list[MuscleParams] = []  # per controlled joint, filled by build
        self.moment = np.zeros(0)  # per muscle, filled by build
        self.l_ref = np.zeros(0)
        self.f_max = np.zeros(0)
        self.vmax = np.zeros(0)

    def _prepare(self, body: BodyModel) -> None:
        self._set_joints(body)
        unknown = sorted(set(self._per_joint) - set(self._joints))
        if unknown:
            raise ValueError(
                f"muscle: per_joint names joints {unknown} that are not controlled; controlled: {list(self._joints)}"
            )
        self.joint_params = [dataclasses.replace(self.params, **self._per_joint.get(j, {})) for j in self._joints]
        self._n_muscles = 2 * len(self._joints)
        geometry = [p.geometry() for p in self.joint_params]
        self.moment = np.concatenate([m for m, _ in geometry])
        self.l_ref = np.concatenate([lref for _, lref in geometry])
        self.f_max = np.repeat([p.f_max for p in self.joint_params], 2)
        self.vmax = np.repeat([p.vmax for p in self.joint_params], 2)

    def muscle_names(self) -> list[str]:
        return [f"{j}_{side}" for j in self._joints for side in ("neg", "pos")]

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n = 2 * len(self._joints)
        return np.zeros(n), np.ones(n)

    def obs_terms(self) -> list[ObsTerm]:
        n = 2 * len(self._joints)
        return [ObsTerm(t, n) for t in ("muscle_length", "muscle_velocity", "muscle_force", "muscle_activation")]

    def actuator_info(self, model, data, block) -> dict[str, np.ndarray]:
        return muscle_info(self.joint_torque(model, data), block, self._n_muscles)

    def joint_angles(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Joint angle and velocity of each muscle's joint (repeated per muscle)."""
        q = np.repeat(data.qpos[self._joint_qpos], 2)  # muscles are listed joint by joint
        dq = np.repeat(data.qvel[self._joint_dof], 2)
        return q, dq


class Muscle(MusclePair):
    """The native muscle: MuJoCo ``general`` actuators, no Python per physics step.

    Keyword arguments are the fields of :class:`MuscleParams`.
    """

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        self._prepare(body)
        for i, name in enumerate(self.muscle_names()):
            joint, p = self._joints[i // 2], self.joint_params[i // 2]
            prm = (p.l_min, p.l_max, p.f_max, 200.0, p.fl_lmin, p.fl_lmax, p.vmax, p.fpmax, p.fvmax)
            lref = self.l_ref[i]
            act = add_joint_actuator(
                spec,
                name=name,
                joint=joint,
                gear=self.moment[i],
                ctrlrange=(0.0, 1.0),
                gaintype=mujoco.mjtGain.mjGAIN_MUSCLE,
                gainprm=prm,
                biastype=mujoco.mjtBias.mjBIAS_MUSCLE,
                biasprm=prm,
                dyntype=mujoco.mjtDyn.mjDYN_FILTER,
                dynprm=(p.dt_a,),
                # MuJoCo normalises L = l_min + (gear q - LR0) / L0; this makes L0 = 1, L = l_i.
                lengthrange=(p.l_min - lref, p.l_max - lref),
            )
            act.actearly = p.actearly

    def actuator_names(self) -> list[str]:
        return self.muscle_names()

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        super().bind(model, data)
        ids = self._actuators
        # live views into data (its arrays never move); observe runs at every control step
        self._length = data.actuator_length[ids]
        self._velocity = data.actuator_velocity[ids]
        self._force = data.actuator_force[ids]
        self._activation = data.act[fast_index(model.actuator_actadr[ids])]
        # observe computes l_i and F_i into kept buffers (the env copies them into the fresh
        # observation at once): no allocation, and the same list every call
        n = self._n_muscles
        self._obs_length, self._obs_force = np.empty(n), np.empty(n)
        self._obs_blocks = [self._obs_length, self._velocity, self._obs_force, self._activation]

    def observe(self, model, data) -> list[np.ndarray]:
        # l_i = actuator_length + l_ref_i and F_i = -actuator_force, written in place (positional
        # ``out``: the cheapest ufunc call); the values are those of ``a + b`` and ``-a``
        _add(self._length, self.l_ref, self._obs_length)
        _negative(self._force, self._obs_force)
        return self._obs_blocks


_add, _negative = np.add, np.negative
