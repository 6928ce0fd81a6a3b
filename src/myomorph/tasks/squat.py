"""Squatting with the FullBody (paper Suppl. B, Table 5; OC/MPC task).

From standing still, reach the squat posture of :func:`myomorph.models.full_body.squat_targets`
(theta_an = -20 deg: ankle +20 deg dorsiflexion, knee -41.8 deg, hip +21.8 deg flexion in this
model's signs; lumbar and cervical 0) within 0.9 s. The cost sums, per control step and
controlled joint, ``w_theta / S_theta (theta - theta_des)^2 + w_dtheta / S_dtheta dtheta^2``
with Table 5's per-joint scales (:data:`~myomorph.models.full_body.S_THETA`, ``S_DTHETA``,
w_theta 2, w_dtheta 1), the form of the smooth-reaching cost without its jerk term.
:func:`squat_cost` scores batches; the env's per-step rewards sum to the same numbers.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

import importlib
from myomorph.checks import number
from myomorph.models.base import BodyModel
from myomorph.tasks._full_body import add_sensors, controlled_addresses
from myomorph.tasks.base import EpisodicCostTask
from myomorph.terms import ObsTerm

fb = importlib.import_module("myomorph.models.full_body")  # the module (myomorph.models exports the function)

COST_TERMS = ("angle", "velocity")


def squat_target_angles(joints=fb.JOINTS, theta_an: float = fb.SQUAT_ANKLE) -> np.ndarray:
    """The desired angle of each controlled joint (model signs, rad): the squat's legs, trunk and neck at 0."""
    legs = fb.squat_targets(theta_an).model_angles()
    return np.array([legs.get(fb.joint_kind(j), 0.0) for j in joints])


def per_joint_scales(joints=fb.JOINTS) -> tuple[np.ndarray, np.ndarray]:
    """Table 5's ``(S_theta, S_dtheta)`` of each controlled joint."""
    kinds = [fb.joint_kind(j) for j in joints]
    return np.array([fb.S_THETA[k] for k in kinds]), np.array([fb.S_DTHETA[k] for k in kinds])


def squat_cost(
    q,
    dq,
    theta_des,
    s_theta,
    s_dtheta,
    *,
    w_theta: float = fb.W_THETA,
    w_dtheta: float = fb.W_DTHETA,
    divergence_cost: float = 1e6,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The squat cost of a batch of trajectories.

    Args:
        q, dq: joint angles and velocities (..., T, n) after control steps 1..T (rad, rad/s).
        theta_des, s_theta, s_dtheta: per joint (n,): the target and Table 5's scales.
        w_theta, w_dtheta: the weights.
        divergence_cost: the cost of a trajectory with a non-finite value (its other terms 0).

    Returns:
        ``(cost, terms)``: cost (...,) and its terms ``angle``, ``velocity``, ``divergence``.
    """
    q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    if q.shape != dq.shape or q.ndim < 2:
        raise ValueError(f"squat_cost: q and dq must both be (..., T, n), got {q.shape} and {dq.shape}")
    with np.errstate(all="ignore"):
        angle = (w_theta / np.asarray(s_theta) * (q - np.asarray(theta_des)) ** 2).sum((-1, -2))
        velocity = (w_dtheta / np.asarray(s_dtheta) * dq**2).sum((-1, -2))
    bad = ~np.isfinite(angle + velocity)
    terms = {
        "angle": np.where(bad, 0.0, angle),
        "velocity": np.where(bad, 0.0, velocity),
        "divergence": np.where(bad, divergence_cost, 0.0),
    }
    return terms["angle"] + terms["velocity"] + terms["divergence"], terms


class FullBodySquat(EpisodicCostTask):
    """Squat from standing (module docstring), for OC and MPC.

    Start: the standing keyframe (upright, feet flat at their static penetration, at rest; the
    controlled joints get N(0, ``qvel_noise``) velocities). Reward per control step: minus the
    step's cost; ``info["cost_terms"]`` holds ``angle`` and ``velocity``. Info also reports
    ``distance`` (norm of the joint-angle errors, rad), ``angle_error`` (per joint) and
    ``hip_height`` (the pelvis origin's height, m). 0.9 s (90 steps); no early termination.
    The scene gets the COM and foot-contact sensors of :mod:`myomorph.tasks._full_body`.

    Args:
        theta_an: the squat's ankle angle (paper convention, rad; -20 deg).
        w_theta, w_dtheta: Table 5's weights.
        qvel_noise: standard deviation of the initial joint velocities (rad/s).
    """

    name = "full_body_squat"
    max_episode_steps = int(round(fb.SQUAT_DURATION / 0.01))

    def __init__(
        self,
        theta_an: float = fb.SQUAT_ANKLE,
        w_theta: float = fb.W_THETA,
        w_dtheta: float = fb.W_DTHETA,
        qvel_noise: float = 0.01,
    ) -> None:
        for key, value in (("w_theta", w_theta), ("w_dtheta", w_dtheta), ("qvel_noise", qvel_noise)):
            number("full_body_squat", key, value, minimum=0.0)  # finite, >= 0, names the parameter
        if not (np.isfinite(theta_an) and abs(theta_an) < math.pi / 2):
            raise ValueError(f"full_body_squat: theta_an must be an angle in (-pi/2, pi/2) rad, got {theta_an!r}")
        self.theta_an = float(theta_an)
        self.w_theta, self.w_dtheta, self.qvel_noise = float(w_theta), float(w_dtheta), float(qvel_noise)
        super().__init__()

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        add_sensors(spec)

    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        super().bind(model, body)
        self._qadr, self._dadr = controlled_addresses(model, body.joints)
        self.theta_des = squat_target_angles(body.joints, self.theta_an)
        self.s_theta, self.s_dtheta = per_joint_scales(body.joints)
        self.start_qpos = model.key_qpos[model.key(fb.STAND_KEY).id].copy()

    def trajectory_cost(self, q, dq, **kwargs):
        """:func:`squat_cost` with this task's parameters."""
        kw = dict(w_theta=self.w_theta, w_dtheta=self.w_dtheta, **kwargs)
        return squat_cost(q, dq, self.theta_des, self.s_theta, self.s_dtheta, **kw)

    def episode_cost(self, traj, model: mujoco.MjModel):
        """The cost of batched rollouts (the states after control steps 1..T), for OC and MPC."""
        return self.trajectory_cost(traj.qpos[:, 1:, self._qadr], traj.qvel[:, 1:, self._dadr])

    def reset(self, model, data, rng) -> None:
        data.qpos[:] = self.start_qpos
        data.qvel[:] = 0.0
        if self.qvel_noise > 0:
            data.qvel[self._dadr] = rng.normal(0.0, self.qvel_noise, size=self._dadr.size)

    def obs_terms(self) -> list[ObsTerm]:
        return [ObsTerm("target_angle", len(self._qadr))]

    def observe(self, model, data) -> list[np.ndarray]:
        return [self.theta_des]

    def step_info(self, model, data, traj) -> dict:
        err = data.qpos[self._qadr] - self.theta_des
        return {"distance": float(np.linalg.norm(err)), "angle_error": err, "hip_height": float(data.qpos[2])}
