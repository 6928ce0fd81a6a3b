"""High-velocity ball serve (paper Eq. 11; OC/MPC task of the six-muscle arm).

A 250 g ball falls in front of the arm; the cost is minus the largest downward ball speed from
the first hit on (0 without a hit). :func:`ball_hit_cost` scores batches; the env's per-step
rewards telescope to the same numbers. The hit test, the episode length and the optional miss
shaping: docs/tasks.md.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from myomorph.models.arm_hill import BALL_RADIUS, BALL_START, HAND_RADIUS, sensor_slices
from myomorph.checks import number
from myomorph.models.base import BodyModel
from myomorph.tasks.base import EpisodicCostTask
from myomorph.terms import ObsTerm

DURATION = 0.7  # s
HIT_TOL = 1e-3  # m/s
COST_TERMS = ("hit_speed", "miss_distance")


def free_fall_deviation(ball_vel, t, gravity, ball_vel0=None) -> np.ndarray:
    """How far (m/s, max over axes) the ball's velocity is from free fall since release at ``t = 0``."""
    v0 = np.zeros(3) if ball_vel0 is None else np.asarray(ball_vel0, dtype=float)
    free = v0[..., None, :] + np.asarray(t)[..., None] * np.asarray(gravity, dtype=float)
    return np.abs(np.asarray(ball_vel) - free).max(-1)


def ball_hit_cost(
    ball_vel: np.ndarray,
    t: np.ndarray,
    *,
    gravity=(9.81, 0.0, 0.0),
    ball_vel0=None,
    hit_tol: float = HIT_TOL,
    window: float | None = None,
    hand_pos: np.ndarray | None = None,
    ball_pos: np.ndarray | None = None,
    miss_weight: float = 0.0,
    contact_offset: float = BALL_RADIUS + HAND_RADIUS,
    divergence_cost: float = 1e6,
    per_step: bool = False,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The ball-serve cost of a batch of trajectories.

    Args:
        ball_vel: the ball's world-frame linear velocity (..., T, 3) after control steps 1..T.
        t: the times of those samples since the ball was released at rest (T,) or (..., T), s.
        gravity: the model's gravity vector (``model.opt.gravity``).
        ball_vel0: the ball's velocity at release (default zero).
        hit_tol: deviation from free fall (m/s) that counts as a hit.
        window: if given, only samples within this many seconds after the first hit count.
        hand_pos, ball_pos: (..., T, 3), needed only when ``miss_weight`` > 0.
        miss_weight: cost per metre of the closest hand-ball surface distance of a miss.
        contact_offset: centre distance minus surface distance (ball + hand radius), m.
        divergence_cost: the cost of a trajectory with a non-finite value (all its other terms 0).
        per_step: return per-step increments (..., T) of each term (they sum to the totals).

    Returns:
        ``(cost, terms)``: the cost (...,) and its terms ``hit_speed`` (minus the hit's
        downward speed, <= 0), ``miss_distance`` (>= 0) and ``divergence``, summing to
        ``cost``; (..., T) increments with ``per_step``.
    """
    v = np.asarray(ball_vel, dtype=float)
    if v.ndim < 2 or v.shape[-1] != 3:
        raise ValueError(f"ball_hit_cost: ball_vel must be (..., T, 3), got {v.shape}")
    n = v.shape[-2]
    t = np.broadcast_to(np.asarray(t, dtype=float), v.shape[:-1])
    g = np.asarray(gravity, dtype=float)
    g_norm = float(np.linalg.norm(g))
    if g.shape != (3,) or not g_norm > 0:
        raise ValueError(f"ball_hit_cost: gravity must be a non-zero 3-vector, got {gravity!r}")
    g_hat = g / g_norm
    v0 = np.zeros(3) if ball_vel0 is None else np.asarray(ball_vel0, dtype=float)
    if miss_weight < 0 or not np.isfinite(miss_weight):
        raise ValueError(f"ball_hit_cost: miss_weight must be non-negative, got {miss_weight!r}")

    with np.errstate(all="ignore"):
        hit_now = free_fall_deviation(v, t, g, v0) > hit_tol
        hit_by = np.logical_or.accumulate(hit_now, axis=-1)
        first = np.argmax(hit_now, axis=-1)  # index of the first hit (0 when none)
        t_first = np.take_along_axis(t, first[..., None], axis=-1)
        counts = hit_by if window is None else hit_by & (t - t_first <= window + 1e-12)
        down = np.maximum(v @ g_hat, 0.0)
        best = np.maximum.accumulate(np.where(counts, down, 0.0), axis=-1)  # M_k, the prefix hit speed
        hit_prefix = np.where(hit_by, -best, 0.0)
        if miss_weight > 0:
            if hand_pos is None or ball_pos is None:
                raise ValueError("ball_hit_cost: miss_weight > 0 needs hand_pos and ball_pos")
            gap = np.linalg.norm(np.asarray(ball_pos, float) - np.asarray(hand_pos, float), axis=-1) - contact_offset
            closest = np.minimum.accumulate(np.maximum(gap, 0.0), axis=-1)
            miss_prefix = np.where(hit_by, 0.0, miss_weight * closest)
        else:
            miss_prefix = np.zeros(v.shape[:-1])
        bad = ~np.isfinite(v).all(axis=(-1, -2))
        if miss_weight > 0:
            bad |= ~np.isfinite(miss_prefix).all(-1)
    if per_step:

        def inc(prefix):
            return np.diff(prefix, axis=-1, prepend=0.0)

        terms = {"hit_speed": inc(hit_prefix), "miss_distance": inc(miss_prefix)}
        divergence = np.zeros(v.shape[:-1])
        if np.any(bad):
            for key in terms:
                terms[key] = np.where(bad[..., None], 0.0, terms[key])
            divergence[..., -1] = np.where(bad, divergence_cost, 0.0)
    else:
        terms = {"hit_speed": hit_prefix[..., n - 1], "miss_distance": miss_prefix[..., n - 1]}
        for key in terms:
            terms[key] = np.where(bad, 0.0, terms[key])
        divergence = np.where(bad, divergence_cost, 0.0)
    terms["divergence"] = divergence
    cost = terms["hit_speed"] + terms["miss_distance"] + terms["divergence"]
    return cost, terms


class BallHit(EpisodicCostTask):
    """Hit the falling ball downward as fast as possible (OC/MPC; module docstring).

    Reward per control step: minus the step's cost increment; ``info["cost_terms"]`` holds the
    increments of ``hit_speed`` and ``miss_distance``. Info also reports ``distance`` (hand-ball
    surface distance, m), ``hit`` (whether the ball has left free fall), ``hit_speed`` (the
    downward speed counted so far, m/s) and ``ball_speed_down`` (now, m/s). The episode lasts
    0.7 s (70 steps, the registry's time limit) and never terminates early.

    Args:
        hit_tol, window, miss_weight: see :func:`ball_hit_cost`.
        ball_start: the ball's initial centre (x, y, z) in m; it starts at rest.
        qvel_noise: standard deviation of the arm's initial joint velocities (rad/s); 0 for OC.
    """

    name = "ball_hit"
    max_episode_steps = int(round(DURATION / 0.01))

    def __init__(
        self,
        hit_tol: float = HIT_TOL,
        window: float | None = None,
        miss_weight: float = 0.0,
        ball_start=BALL_START,
        qvel_noise: float = 0.01,
    ) -> None:
        for key, value in (("hit_tol", hit_tol), ("miss_weight", miss_weight), ("qvel_noise", qvel_noise)):
            number("ball_hit", key, value, minimum=0.0)  # finite, >= 0, names the parameter
        if not hit_tol > 0:
            raise ValueError(f"ball_hit: hit_tol must be positive, got {hit_tol!r}")
        if window is not None and not window >= 0:
            raise ValueError(f"ball_hit: window must be None or >= 0, got {window!r}")
        self.hit_tol, self.window, self.miss_weight = float(hit_tol), window, float(miss_weight)
        self.ball_start = np.asarray(ball_start, dtype=float)
        if self.ball_start.shape != (3,) or not np.isfinite(self.ball_start).all():
            raise ValueError(f"ball_hit: ball_start must be a finite (x, y, z), got {ball_start!r}")
        self.qvel_noise = float(qvel_noise)
        super().__init__()

    def cost_kwargs(self, model: mujoco.MjModel | None = None) -> dict:
        """This task's parameters as keyword arguments of :func:`ball_hit_cost`."""
        kw = dict(hit_tol=self.hit_tol, window=self.window, miss_weight=self.miss_weight)
        if model is not None:
            kw["gravity"] = model.opt.gravity.copy()
        return kw

    def trajectory_cost(self, ball_vel, t, model: mujoco.MjModel | None = None, **kwargs):
        """:func:`ball_hit_cost` with this task's parameters (and ``model``'s gravity)."""
        return ball_hit_cost(ball_vel, t, **{**self.cost_kwargs(model), **kwargs})

    def episode_cost(self, traj, model: mujoco.MjModel):
        """The cost of batched rollouts (:class:`myomorph.optim.Trajectories`), for OC and MPC.

        The ball's velocity is its free joint's linear velocity (world frame) after each control
        step; positions for ``miss_weight`` come from the model's ``hand_pos``/``ball_pos`` sensors.
        """
        vel = traj.qvel[:, :, self._bv : self._bv + 3]
        t = traj.dt * np.arange(1, vel.shape[1])
        kwargs = {}
        if self.miss_weight > 0:
            sl = sensor_slices(model)
            kwargs = {
                "hand_pos": traj.sensordata[:, 1:, sl["hand_pos"]],
                "ball_pos": traj.sensordata[:, 1:, sl["ball_pos"]],
            }
        return self.trajectory_cost(vel[:, 1:], t, model, ball_vel0=vel[:, 0], **kwargs)

    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        super().bind(model, body)
        self._hand = model.site(body.sites["hand"]).id
        joints = [model.joint(j) for j in body.joints]
        self._dadr = np.array([j.dofadr[0] for j in joints])
        ball = model.joint("ball")
        self._bq, self._bv = int(ball.qposadr[0]), int(ball.dofadr[0])
        self._ball_body = model.body("ball").id
        self._offset = float(model.geom("ball").size[0] + model.geom("hand").size[0])
        self._g = model.opt.gravity.copy()
        self._g_hat = self._g / np.linalg.norm(self._g)

    def reset(self, model, data, rng) -> None:
        if self.qvel_noise > 0:
            data.qvel[self._dadr] = rng.normal(0.0, self.qvel_noise, size=self._dadr.size)
        data.qpos[self._bq : self._bq + 3] = self.ball_start
        data.qpos[self._bq + 3 : self._bq + 7] = (1.0, 0.0, 0.0, 0.0)
        data.qvel[self._bv : self._bv + 6] = 0.0

    def obs_terms(self) -> list[ObsTerm]:
        return [ObsTerm("ball_position", 3), ObsTerm("ball_velocity", 3), ObsTerm("hand_position", 3)]

    def observe(self, model, data) -> list[np.ndarray]:
        return [data.qpos[self._bq : self._bq + 3], data.qvel[self._bv : self._bv + 3], data.site_xpos[self._hand]]

    def step_info(self, model, data, traj) -> dict:
        vel = traj.qvel[0, :, self._bv : self._bv + 3]
        t = traj.dt * np.arange(1, vel.shape[0])
        hit = bool(free_fall_deviation(vel[1:], t, self._g, vel[0]).max() > self.hit_tol)
        delta = data.qpos[self._bq : self._bq + 3] - data.site_xpos[self._hand]
        gap = math.sqrt(float(delta @ delta)) - self._offset
        return {
            "distance": max(gap, 0.0),
            "hit": hit,
            "hit_speed": -self._totals["hit_speed"],
            "ball_speed_down": float(data.qvel[self._bv : self._bv + 3] @ self._g_hat),
        }
