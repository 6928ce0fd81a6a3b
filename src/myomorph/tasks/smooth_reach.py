"""Smooth point-reaching (paper Eq. 10, Table 5; OC/MPC task of the six-muscle arm).

The cost sums, per control step and joint, the scaled squared angle error to 90/90 deg, the
scaled squared velocity and the weighted squared jerk; :func:`smooth_reach_cost` scores batches,
and the env's per-step rewards sum to the same numbers. The jerk stencil and why the jerk
weight is 1e-6 (the literal Eq. 10 makes not moving optimal): docs/tasks.md.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from myomorph.models.arm_hill import remove_ball
from myomorph.checks import number
from myomorph.models.base import BodyModel
from myomorph.tasks.base import EpisodicCostTask
from myomorph.terms import ObsTerm

THETA_DES = (math.pi / 2, math.pi / 2)  # rad, shoulder and elbow (paper Suppl. D)
S_THETA = (2.45, 2.45)  # rad (Table 5)
S_DTHETA = (18.7, 27.9)  # rad/s (Table 5)
W_THETA = 2.0
W_DTHETA = 1.0
W_JERK = 1e-6  # our choice; 1.0 is the literal Eq. 10 (see the module docstring)
DURATION = 0.9  # s
COST_TERMS = ("angle", "velocity", "jerk")
#: Where every morphology starts (rad, shoulder and elbow): the hanging arm, q = 0, at rest. The
#: Hill-muscle arm hangs there at zero stimulation (its passive elements are slack at q = 0: the
#: relaxed-posture rule, docs/models.md), so the task asks for the full 90/90 deg movement.
#: (Before that rule the muscle arm's stretched flexors lifted it to (0.591, 0.453) rad, and the
#: task started every morphology there.)
REST_POSTURE = (0.0, 0.0)


def can_collide(model: mujoco.MjModel) -> bool:
    """Whether any two geoms of ``model`` could ever make a contact: an explicit ``<pair>``, or
    two geoms on different bodies whose ``contype``/``conaffinity`` bits match (MuJoCo's filter;
    the parent-child and weld exclusions, which only remove pairs, are ignored)."""
    if model.npair:
        return True
    ctype, caff, body = model.geom_contype, model.geom_conaffinity, model.geom_bodyid
    match = ((ctype[:, None] & caff[None, :]) | (ctype[None, :] & caff[:, None])) != 0
    return bool((match & (body[:, None] != body[None, :])).any())


def _pair(name: str, value) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (2,)).copy()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"smooth_reach: {name} must be finite, got {value!r}")
    return arr


def smooth_reach_cost(
    q: np.ndarray,
    dq: np.ndarray,
    dt: float,
    dq0: np.ndarray | None = None,
    *,
    theta_des=THETA_DES,
    s_theta=S_THETA,
    s_dtheta=S_DTHETA,
    w_theta: float = W_THETA,
    w_dtheta: float = W_DTHETA,
    w_jerk: float = W_JERK,
    divergence_cost: float = 1e12,
    per_step: bool = False,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The smooth point-reaching cost of a batch of trajectories.

    Args:
        q: joint angles (..., T, 2) in rad after control steps 1..T (shoulder, elbow).
        dq: joint velocities (..., T, 2) in rad/s at the same instants.
        dt: the control step in s (the jerk stencil's spacing).
        dq0: the initial joint velocities (..., 2) (default zero, the arm at rest).
        theta_des, s_theta, s_dtheta, w_theta, w_dtheta, w_jerk: the cost parameters
            (module docstring; scalars or one per joint for the first three).
        divergence_cost: the cost of a trajectory with a non-finite value (its terms are then
            0 but for ``divergence``), so that an optimiser never sees NaN.
        per_step: also return the per-step costs (..., T) of each term instead of sums.

    Returns:
        ``(cost, terms)``: the episodic cost (...,) and a dict of its terms ``angle``,
        ``velocity``, ``jerk`` and ``divergence``, each (...,) (or (..., T) with
        ``per_step``), summing to ``cost``.
    """
    q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    if q.shape != dq.shape or q.ndim < 2 or q.shape[-1] != 2:
        raise ValueError(f"smooth_reach_cost: q and dq must both be (..., T, 2), got {q.shape} and {dq.shape}")
    if not dt > 0:
        raise ValueError(f"smooth_reach_cost: dt must be positive, got {dt!r}")
    batch = q.shape[:-2]
    dq0 = np.zeros(batch + (2,)) if dq0 is None else np.broadcast_to(np.asarray(dq0, dtype=float), batch + (2,))
    theta_des, s_theta, s_dtheta = _pair("theta_des", theta_des), _pair("s_theta", s_theta), _pair("s_dtheta", s_dtheta)

    with np.errstate(all="ignore"):
        angle = (w_theta / s_theta * (q - theta_des) ** 2).sum(-1)
        velocity = (w_dtheta / s_dtheta * dq**2).sum(-1)
        prev = np.concatenate([dq0[..., None, :], dq0[..., None, :], dq], axis=-2)  # dq_{-1}, dq_0, dq_1..T
        jerk_rate = (prev[..., 2:, :] - 2 * prev[..., 1:-1, :] + prev[..., :-2, :]) / dt**2
        jerk = (w_jerk * jerk_rate**2).sum(-1)
    terms = {"angle": angle, "velocity": velocity, "jerk": jerk}
    bad = ~np.isfinite(angle + velocity + jerk).all(-1) | ~np.isfinite(dq0).all(-1)
    if not per_step:
        terms = {k: v.sum(-1) for k, v in terms.items()}
    div_shape = terms["angle"].shape
    divergence = np.zeros(div_shape)
    if np.any(bad):
        mask = bad if not per_step else np.broadcast_to(bad[..., None], div_shape)
        for key in terms:
            terms[key] = np.where(mask, 0.0, terms[key])
        if per_step:  # the whole penalty at the last step
            divergence[..., -1] = np.where(bad, divergence_cost, 0.0)
        else:
            divergence = np.where(bad, divergence_cost, 0.0)
    terms["divergence"] = divergence
    cost = terms["angle"] + terms["velocity"] + terms["jerk"] + terms["divergence"]
    return cost, terms


class SmoothReach(EpisodicCostTask):
    """Smooth point-reaching to theta_des with the six-muscle arm's body (OC/MPC).

    Reward per control step: minus the step's cost (module docstring), derived from
    :meth:`episode_cost` (:class:`~myomorph.tasks.base.EpisodicCostTask`); ``info["cost_terms"]``
    holds the step's ``angle``, ``velocity`` and ``jerk`` costs (``reward_terms`` their
    negatives), ``info["distance"]`` the hand's distance (m) from where it is at theta_des and
    ``info["angle_error"]`` the joint-angle errors (rad). The episode is 0.9 s (90 steps, the
    registry's time limit); it never terminates early. The scene has no ball: :meth:`build` removes
    ArmHill's (its sensors are then shoulder/elbow position and velocity and ``hand_pos``).

    Args:
        theta_des, s_theta, s_dtheta, w_theta, w_dtheta, w_jerk: see :func:`smooth_reach_cost`.
        qvel_noise: standard deviation of the initial joint velocities (rad/s); 0 for OC.
        initial_angles: the start posture (rad); default :data:`REST_POSTURE`, the same for
            every morphology.
    """

    name = "smooth_reach"
    max_episode_steps = int(round(DURATION / 0.01))

    def __init__(
        self,
        theta_des=THETA_DES,
        s_theta=S_THETA,
        s_dtheta=S_DTHETA,
        w_theta: float = W_THETA,
        w_dtheta: float = W_DTHETA,
        w_jerk: float = W_JERK,
        qvel_noise: float = 0.01,
        initial_angles=REST_POSTURE,
    ) -> None:
        self.theta_des = _pair("theta_des", theta_des)
        self.initial_angles = _pair("initial_angles", initial_angles)
        self.s_theta, self.s_dtheta = _pair("s_theta", s_theta), _pair("s_dtheta", s_dtheta)
        if np.any(self.s_theta <= 0) or np.any(self.s_dtheta <= 0):
            raise ValueError("smooth_reach: s_theta and s_dtheta must be positive")
        for key, value in (
            ("w_theta", w_theta),
            ("w_dtheta", w_dtheta),
            ("w_jerk", w_jerk),
            ("qvel_noise", qvel_noise),
        ):
            number("smooth_reach", key, value, minimum=0.0)  # finite, >= 0, names the parameter
        self.w_theta, self.w_dtheta, self.w_jerk = float(w_theta), float(w_dtheta), float(w_jerk)
        self.qvel_noise = float(qvel_noise)
        super().__init__()

    def cost_kwargs(self) -> dict:
        """This task's parameters as keyword arguments of :func:`smooth_reach_cost`."""
        return dict(
            theta_des=self.theta_des,
            s_theta=self.s_theta,
            s_dtheta=self.s_dtheta,
            w_theta=self.w_theta,
            w_dtheta=self.w_dtheta,
            w_jerk=self.w_jerk,
        )

    def trajectory_cost(self, q, dq, dt, dq0=None, **kwargs):
        """:func:`smooth_reach_cost` with this task's parameters."""
        return smooth_reach_cost(q, dq, dt, dq0, **{**self.cost_kwargs(), **kwargs})

    def episode_cost(self, traj, model: mujoco.MjModel):
        """The cost of batched rollouts (:class:`myomorph.optim.Trajectories`), for OC and MPC."""
        q, dq = traj.qpos[:, 1:, self._qadr], traj.qvel[:, 1:, self._dadr]
        return self.trajectory_cost(q, dq, traj.dt, dq0=traj.qvel[:, 0, self._dadr])

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        """Reaching has no ball: remove ArmHill's ball (and its sensors) from the scene."""
        remove_ball(spec)

    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        super().bind(model, body)
        if not can_collide(model):  # without the ball nothing touches: skip collision detection
            model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        self._hand = model.site(body.sites["hand"]).id
        joints = [model.joint(j) for j in body.joints]
        if len(joints) != 2:
            raise ValueError(f"smooth_reach: needs a two-joint arm, got joints {body.joints}")
        self._qadr = np.array([j.qposadr[0] for j in joints])
        self._dadr = np.array([j.dofadr[0] for j in joints])
        scratch = mujoco.MjData(model)
        scratch.qpos[self._qadr] = self.theta_des
        mujoco.mj_kinematics(model, scratch)
        self.target_hand = scratch.site_xpos[self._hand].copy()

    def reset(self, model, data, rng) -> None:
        data.qpos[self._qadr] = self.initial_angles
        data.qvel[self._dadr] = rng.normal(0.0, self.qvel_noise, size=2) if self.qvel_noise > 0 else np.zeros(2)

    def obs_terms(self) -> list[ObsTerm]:
        return [ObsTerm("target_angle", 2), ObsTerm("hand_position", 3)]

    def observe(self, model, data) -> list[np.ndarray]:
        return [self.theta_des, data.site_xpos[self._hand]]

    def step_info(self, model, data, traj) -> dict:
        delta = data.site_xpos[self._hand] - self.target_hand
        return {"distance": math.sqrt(float(delta @ delta)), "angle_error": data.qpos[self._qadr] - self.theta_des}
