"""The reference MuJoCo-style muscle: the paper's equations in NumPy, stepped from Python.

Same parameters, names and observations as the native :class:`~myomorph.morphologies.muscle.Muscle`
and, with the default switches, the same numbers (tested to 1e-9). It also carries what the native
actuator cannot express:

* ``curves="flv"``: the FLV.m curves of the paper's released code instead of MuJoCo's engine curves;
* ``ablate``: any of ``"fl"`` (FL = 1), ``"fv"`` (FV = 1), ``"activation"`` (no activation
  dynamics, a = u).

Order of operations matches MuJoCo's: the force of a physics step uses the activation at the start
of the step, then a <- a + dt / dt_a (u - a) (explicit Euler, as MuJoCo integrates ``filter``
dynamics). The torque reaches the joints through one unlimited motor actuator per joint.
"""

from __future__ import annotations

import mujoco
import numpy as np

from myomorph.models.base import BodyModel
from myomorph.morphologies._actuators import add_joint_actuator
from myomorph.morphologies.curves import force_length, force_passive, force_velocity
from myomorph.morphologies.muscle import MuscleParams, MusclePair

ABLATIONS = ("fl", "fv", "activation")


def muscle_forces(
    q: np.ndarray,
    dq: np.ndarray,
    act: np.ndarray,
    moment: np.ndarray,
    l_ref: np.ndarray,
    params: MuscleParams,
    curves: str = "engine",
    ablate: tuple[str, ...] = (),
    f_max: np.ndarray | None = None,
    vmax: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Fibre length, velocity and force of each muscle, and its torque contribution.

    Args:
        q, dq: angle and velocity of each muscle's joint (one entry per muscle).
        act: activation of each muscle.
        moment, l_ref: m_i and l_ref_i of each muscle.
        params: the muscle parameters.
        curves: ``"engine"`` or ``"flv"``.
        ablate: switches from :data:`ABLATIONS` (``"activation"`` is handled by the caller).
        f_max, vmax: per-muscle values overriding ``params.f_max`` and ``params.vmax``.

    Returns:
        dict with ``length``, ``velocity``, ``force`` (N, >= 0 when pulling) and ``torque``
        (-m_i F_i, N m) per muscle.
    """
    length = moment * q + l_ref
    velocity = moment * dq
    fl = np.ones_like(length) if "fl" in ablate else force_length(length, params.fl_lmin, params.fl_lmax, curves)
    vmax = params.vmax if vmax is None else vmax
    fv = np.ones_like(length) if "fv" in ablate else force_velocity(velocity / vmax, params.fvmax)
    fp = force_passive(length, params.fl_lmax, params.fpmax, curves)
    force = (params.f_max if f_max is None else f_max) * (fl * fv * act + fp)
    return {"length": length, "velocity": velocity, "force": force, "torque": -moment * force}


class ReferenceMuscle(MusclePair):
    """The muscle pair computed in Python at every physics step.

    Args:
        curves: ``"engine"`` (MuJoCo's, default) or ``"flv"`` (the paper code's FLV.m curves).
        ablate: a tuple of :data:`ABLATIONS` to switch off.
        **params: fields of :class:`MuscleParams`.
    """

    python_step = True

    def __init__(self, curves: str = "engine", ablate: tuple[str, ...] | list[str] = (), **params: float) -> None:
        super().__init__(**params)
        if curves not in ("engine", "flv"):
            raise ValueError(f"muscle: unknown curves {curves!r}; choose 'engine' or 'flv'")
        bad = sorted(set(ablate) - set(ABLATIONS))
        if bad:
            raise ValueError(f"muscle: unknown ablation(s) {bad}; choose from {list(ABLATIONS)}")
        self.curves, self.ablate = curves, tuple(ablate)
        self._u = np.zeros(0)
        self._act = np.zeros(0)

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        self._prepare(body)
        for joint, name in zip(self._joints, self.actuator_names()):
            add_joint_actuator(spec, name=name, joint=joint, gear=1.0)
        self._u = np.zeros(2 * len(self._joints))
        self._act = np.zeros(2 * len(self._joints))
        self._actearly = np.repeat([p.actearly for p in self.joint_params], 2)
        self._timestep = spec.option.timestep

    def actuator_names(self) -> list[str]:
        return [f"{j}_muscle_torque" for j in self._joints]

    def apply_action(self, model, data, action) -> None:
        self._u = np.array(action, dtype=float)
        if "activation" in self.ablate:
            self._act = self._u.copy()

    def reset(self, model, data) -> None:
        self._u[:] = 0.0
        self._act[:] = 0.0

    def _quantities(self, data) -> dict[str, np.ndarray]:
        q, dq = self.joint_angles(data)
        return muscle_forces(
            q,
            dq,
            self._force_activation(),
            self.moment,
            self.l_ref,
            self.params,
            self.curves,
            self.ablate,
            self.f_max,
            self.vmax,
        )

    def _force_activation(self) -> np.ndarray:
        """The activation the force uses: now, or after the step's update with ``actearly``."""
        if "activation" in self.ablate or not self._actearly.any():
            return self._act
        return np.where(self._actearly, self._next_activation(), self._act)

    def _next_activation(self) -> np.ndarray:
        return self._act + self._timestep / self.params.dt_a * (self._u - self._act)

    def update_forces(self, model, data) -> None:
        torque = self._quantities(data)["torque"]
        data.ctrl[self._actuators] = torque[0::2] + torque[1::2]

    def after_physics_step(self, model, data) -> None:
        if "activation" not in self.ablate:
            self._act = self._next_activation()

    def get_state(self) -> np.ndarray:
        return np.concatenate([self._u, self._act])

    def set_state(self, state: np.ndarray) -> None:
        n = self._u.size
        self._u, self._act = np.array(state[:n], dtype=float), np.array(state[n:], dtype=float)

    def set_activation(self, act: np.ndarray) -> None:
        """Set the activation state directly (tests, initial conditions)."""
        self._act = np.array(act, dtype=float)

    def observe(self, model, data) -> list[np.ndarray]:
        qty = self._quantities(data)
        return [qty["length"], qty["velocity"], qty["force"], self._act]

    def joint_torque(self, model, data) -> np.ndarray:
        torque = self._quantities(data)["torque"]
        return torque[0::2] + torque[1::2]
