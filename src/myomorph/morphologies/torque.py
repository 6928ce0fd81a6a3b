"""Ideal torque, PD and low-pass torque morphologies (paper Suppl. E.4), all native MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np

from myomorph.models.base import BodyModel
from myomorph.morphologies._actuators import add_joint_actuator
from myomorph.morphologies.base import Morphology, check_positive, per_joint
from myomorph.terms import ObsTerm


class _JointMotors(Morphology):
    """Shared parts of the one-actuator-per-joint morphologies.

    Observation terms (paper Table 6): actuator lengths, velocities and forces, straight from
    MuJoCo's ``actuator_length``, ``actuator_velocity`` and ``actuator_force``.
    """

    suffix = "motor"
    reads_tendons = False  # motors at the joints

    def __init__(self, tau_max: float | list[float] | None = None) -> None:
        super().__init__()
        if tau_max is None:
            raise ValueError(
                f"{self.name}: tau_max is required (the body's domain sets it; "
                "e.g. morphology_kwargs={'tau_max': 30.0})"
            )
        self._tau_max_arg = tau_max
        self.tau_max = np.zeros(0)

    def _prepare(self, body: BodyModel) -> None:
        self._set_joints(body)
        self.tau_max = per_joint(self.name, "tau_max", self._tau_max_arg, len(body.joints))
        check_positive(self.name, tau_max=self.tau_max)

    def actuator_names(self) -> list[str]:
        return [f"{j}_{self.suffix}" for j in self._joints]

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self._joints)
        return -np.ones(n), np.ones(n)

    def obs_terms(self) -> list[ObsTerm]:
        n = len(self._joints)
        return [ObsTerm("actuator_length", n), ObsTerm("actuator_velocity", n), ObsTerm("actuator_force", n)]

    def bind(self, model, data) -> None:
        super().bind(model, data)
        ids = self._actuators
        self._views = [data.actuator_length[ids], data.actuator_velocity[ids], data.actuator_force[ids]]

    def observe(self, model, data) -> list[np.ndarray]:
        return self._views  # live views into data; the env copies them into the observation


class Torque(_JointMotors):
    """Ideal torque: tau = tau_max * u, u in [-1, 1] (a MuJoCo motor with gear tau_max).

    Args:
        tau_max: maximum torque per joint in N m (scalar or one per joint; the body's domain
            gives the default, e.g. 30 on ArmMuJoCo).
    """

    name = "torque"

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        self._prepare(body)
        for joint, name, tmax in zip(self._joints, self.actuator_names(), self.tau_max):
            add_joint_actuator(spec, name=name, joint=joint, gear=tmax, ctrlrange=(-1.0, 1.0))


class LowPassTorque(_JointMotors):
    """Torque through a first-order filter: a <- a + dt_sim/dt (u - a); tau = tau_max * a.

    MuJoCo's ``filter`` dynamics integrated by the Euler integrator is exactly the paper's
    discrete update, stepped at the physics time step.

    Args:
        dt: the filter time constant in seconds (``lowpass-fast``: 0.01, ``lowpass-slow``: 1.0).
        tau_max: maximum torque per joint in N m.
    """

    name = "lowpass"
    suffix = "lowpass"

    def __init__(self, dt: float = 0.01, tau_max: float | list[float] | None = None) -> None:
        super().__init__(tau_max)
        check_positive("lowpass", dt=dt)
        self.dt = float(dt)

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        self._prepare(body)
        for joint, name, tmax in zip(self._joints, self.actuator_names(), self.tau_max):
            add_joint_actuator(
                spec,
                name=name,
                joint=joint,
                gear=tmax,
                ctrlrange=(-1.0, 1.0),
                dyntype=mujoco.mjtDyn.mjDYN_FILTER,
                dynprm=(self.dt,),
            )


class PD(_JointMotors):
    """PD position control (Peng & van de Panne 2017): tau = kp (q_hat - q) - kd dq, clipped.

    The action u in [-1, 1] is the target angle scaled to the joint range,
    q_hat = centre + u * half_range, so ``ctrl = action`` and the gains live in the actuator:
    gain = kp * half_range, bias = kp * centre - kp q - kd dq, force range +-tau_max.

    Gains are per body, tuned by hand (``myomorph step-response``) and declared by its domain
    (ArmMuJoCo: ``myomorph.envs.domains.arm_mujoco.PD_GAINS``).

    Args:
        kp: proportional gain per joint (N m / rad).
        kd: derivative gain per joint (N m s / rad).
        tau_max: torque limit per joint (N m).
    """

    name = "pd"
    suffix = "pd"

    def __init__(
        self,
        kp: float | list[float] | None = None,
        kd: float | list[float] | None = None,
        tau_max: float | list[float] | None = None,
    ) -> None:
        super().__init__(tau_max)
        if kp is None or kd is None:
            raise ValueError("pd: kp and kd are required (the body's domain sets them)")
        self._kp_arg, self._kd_arg = kp, kd
        self.kp = self.kd = np.zeros(0)

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        self._prepare(body)
        n = len(self._joints)
        self.kp = per_joint("pd", "kp", self._kp_arg, n)
        self.kd = per_joint("pd", "kd", self._kd_arg, n)
        check_positive("pd", kp=self.kp)
        if np.any(self.kd < 0):
            raise ValueError(f"pd: kd must be non-negative, got {self._kd_arg!r}")
        for i, (joint, name) in enumerate(zip(self._joints, self.actuator_names())):
            lo, hi = spec.joint(joint).range
            if not hi > lo:
                raise ValueError(f"pd: joint {joint!r} needs a finite range to scale targets to")
            centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
            kp, kd, tmax = self.kp[i], self.kd[i], self.tau_max[i]
            add_joint_actuator(
                spec,
                name=name,
                joint=joint,
                gear=1.0,
                ctrlrange=(-1.0, 1.0),
                gainprm=(kp * half,),
                biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                biasprm=(kp * centre, -kp, -kd),
                forcerange=(-tmax, tmax),
            )

    def target_angle(self, model: mujoco.MjModel, action: np.ndarray) -> np.ndarray:
        """The joint angles q_hat that an action asks for."""
        lo, hi = model.jnt_range[[model.joint(j).id for j in self._joints]].T
        return 0.5 * (lo + hi) + np.asarray(action) * 0.5 * (hi - lo)


class PDGains(_JointMotors):
    """PD toward fixed targets with time-varying gains, the OC baseline of paper Suppl. F.2.

    tau = clip(kp (q_hat - q) - kd dq, +-tau_max) with q_hat fixed (e.g. the reaching target)
    and the action = (kp per joint, kd per joint) as fractions of (kp_max, kd_max) in [0, 1],
    which an optimiser changes every c seconds. Native: per joint one actuator with affine gain
    kp_max (q_hat - q) and ctrl kp / kp_max, one with affine gain -kd_max dq and ctrl
    kd / kd_max, and the joint's total actuator force limited to +-tau_max.

    Args:
        target: q_hat per joint (rad); default 90 degrees, the smooth-reaching target.
        kp_max, kd_max: the largest gains an action can ask for (N m/rad, N m s/rad), one for
            all joints or one per joint. A body's domain may centre them on its hand-tuned PD
            gains (ArmHill: twice them, so the action 0.5 is the tuned controller).
        tau_max: torque limit per joint (N m).
    """

    name = "pd-gains"

    def __init__(
        self,
        target: float | list[float] = np.pi / 2,
        kp_max: float | list[float] = 300.0,
        kd_max: float | list[float] = 50.0,
        tau_max: float | list[float] | None = None,
    ) -> None:
        super().__init__(tau_max)
        check_positive("pd-gains", kp_max=kp_max, kd_max=kd_max)
        self._target_arg, self._kp_max_arg, self._kd_max_arg = target, kp_max, kd_max
        self.target = self.kp_max = self.kd_max = np.zeros(0)

    def actuator_names(self) -> list[str]:
        return [f"{j}_kp" for j in self._joints] + [f"{j}_kd" for j in self._joints]

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        self._prepare(body)
        n = len(self._joints)
        self.target = per_joint("pd-gains", "target", self._target_arg, n)
        self.kp_max = per_joint("pd-gains", "kp_max", self._kp_max_arg, n)
        self.kd_max = per_joint("pd-gains", "kd_max", self._kd_max_arg, n)
        for joint, tmax in zip(self._joints, self.tau_max):
            spec.joint(joint).actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
            spec.joint(joint).actfrcrange = [-tmax, tmax]
        for joint, q_hat, kp_max in zip(self._joints, self.target, self.kp_max):
            add_joint_actuator(
                spec,
                name=f"{joint}_kp",
                joint=joint,
                ctrlrange=(0.0, 1.0),
                gaintype=mujoco.mjtGain.mjGAIN_AFFINE,
                gainprm=(kp_max * q_hat, -kp_max, 0.0),
            )
        for joint, kd_max in zip(self._joints, self.kd_max):
            add_joint_actuator(
                spec,
                name=f"{joint}_kd",
                joint=joint,
                ctrlrange=(0.0, 1.0),
                gaintype=mujoco.mjtGain.mjGAIN_AFFINE,
                gainprm=(0.0, 0.0, -kd_max),
            )

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n = 2 * len(self._joints)
        return np.zeros(n), np.ones(n)

    def obs_terms(self) -> list[ObsTerm]:
        return [ObsTerm("joint_torque", len(self._joints))]

    def bind(self, model, data) -> None:
        Morphology.bind(self, model, data)
        self._views = [data.qfrc_actuator[self._joint_dof]]
