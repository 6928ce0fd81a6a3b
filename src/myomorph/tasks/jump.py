"""Maximum-height jumping with the FullBody from a squat (Pandy et al. 1990; OC/MPC task).

Pandy's objective at lift-off t_l: ``z + max(dz, 0)^2 / (2 g) - |x| - |y|`` of the body's
centre of mass, the height it reaches in free flight less its horizontal drift (x, y measured
from where the COM starts); the cost is its negative. Lift-off is the first recorded state
(control step, every 10 ms) at which no foot touches the floor: every foot contact sphere's
bottom is above it (:func:`~myomorph.tasks._full_body.foot_clearance`, MuJoCo's contact
condition); without a lift-off the episode's last state counts.
After lift-off the cost no longer changes. ``max(dz, 0)``: at a true lift-off dz > 0; at the
fallback last state a falling COM must not score as a rising one (our addition to Pandy's form).
:func:`jump_cost` scores batches from the sensors; the env's per-step rewards sum to it.
"""

from __future__ import annotations

import mujoco
import numpy as np

import importlib
from myomorph.checks import number
from myomorph.models.base import BodyModel
from myomorph.tasks._full_body import (
    add_sensors,
    controlled_addresses,
    foot_clearance,
    foot_radii,
    grounded_qpos,
    sensor_slices,
)
from myomorph.tasks.base import EpisodicCostTask
from myomorph.terms import ObsTerm

fb = importlib.import_module("myomorph.models.full_body")  # the module (myomorph.models exports the function)

DURATION = 0.6  # s: push-off from the squat takes about 0.3-0.4 s; the rest is margin
COST_TERMS = ("height", "drift")


def jump_cost(
    com_pos,
    com_vel,
    clearance,
    *,
    gravity: float = 9.81,
    com0=None,
    divergence_cost: float = 1e6,
    clearance_tol: float = 0.0,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Pandy's jump cost of a batch of trajectories.

    Args:
        com_pos, com_vel: COM position and velocity (..., T, 3) after control steps 1..T (m, m/s).
        clearance: heights of the foot contact spheres' bottoms above the floor (..., T, k) at
            the same instants (m); airborne where all are ``> clearance_tol``.
        gravity: |g| (m/s^2).
        com0: the COM's start (..., 3) that x and y are measured from (default the origin).
        divergence_cost: the cost of a trajectory with a non-finite value (its other terms 0).

    Returns:
        ``(cost, terms)``: cost (...,) and its terms ``height`` (minus ``z + max(dz, 0)^2/2g`` at
        lift-off), ``drift`` (``|x| + |y|`` there) and ``divergence``; also ``liftoff`` is not a
        term: see :func:`liftoff_index`.
    """
    p, v, f = (np.asarray(a, dtype=float) for a in (com_pos, com_vel, clearance))
    if p.ndim < 2 or p.shape[-1] != 3 or v.shape != p.shape or f.shape[:-1] != p.shape[:-1]:
        raise ValueError(
            f"jump_cost: com_pos, com_vel (..., T, 3) and clearance (..., T, k) must agree, "
            f"got {p.shape}, {v.shape}, {f.shape}"
        )
    if not gravity > 0:
        raise ValueError(f"jump_cost: gravity must be positive, got {gravity!r}")
    c0 = (
        np.zeros(p.shape[:-2] + (3,)) if com0 is None else np.broadcast_to(np.asarray(com0, float), p.shape[:-2] + (3,))
    )
    k = liftoff_index(f, clearance_tol)[..., None, None]
    at_p = np.take_along_axis(p, np.broadcast_to(k, p.shape[:-2] + (1, 3)), axis=-2)[..., 0, :]
    at_v = np.take_along_axis(v, np.broadcast_to(k, p.shape[:-2] + (1, 3)), axis=-2)[..., 0, :]
    with np.errstate(all="ignore"):
        height = -(at_p[..., 2] + np.maximum(at_v[..., 2], 0.0) ** 2 / (2.0 * gravity))
        drift = np.abs(at_p[..., 0] - c0[..., 0]) + np.abs(at_p[..., 1] - c0[..., 1])
    bad = ~(np.isfinite(p).all((-1, -2)) & np.isfinite(v).all((-1, -2)) & np.isfinite(f).all((-1, -2)))
    terms = {
        "height": np.where(bad, 0.0, height),
        "drift": np.where(bad, 0.0, drift),
        "divergence": np.where(bad, divergence_cost, 0.0),
    }
    return terms["height"] + terms["drift"] + terms["divergence"], terms


def liftoff_index(clearance, clearance_tol: float = 0.0) -> np.ndarray:
    """Index (...,) along T of the first sample with no foot contact (every clearance
    ``> clearance_tol``), else the last sample."""
    air = (np.asarray(clearance) > clearance_tol).all(-1)
    first = np.argmax(air, axis=-1)
    return np.where(air.any(-1), first, air.shape[-1] - 1)


class FullBodyJump(EpisodicCostTask):
    """Jump as high as possible from the squat (module docstring), for OC and MPC.

    Start: the squat posture of :func:`~myomorph.models.full_body.squat_qpos`, feet flat on the
    floor at the standing keyframe's static penetration, at rest (controlled joints:
    N(0, ``qvel_noise``) velocities). Reward per control step: minus the step's cost increment
    (``height``, ``drift`` in ``info["cost_terms"]``), nonzero only up to lift-off. Info:
    ``com_height`` (m), ``airborne`` (no foot contact now), ``lifted_off`` (at some step so far)
    and ``jump_height`` (the objective so far, m). 0.6 s (60 steps), no early termination.

    Args:
        theta_an: the start squat's ankle angle (paper convention, rad).
        qvel_noise: standard deviation of the initial joint velocities (rad/s).
        clearance_tol: height (m) above the floor that every foot sphere must clear for lift-off.
    """

    name = "full_body_jump"
    max_episode_steps = int(round(DURATION / 0.01))

    def __init__(self, theta_an: float = fb.SQUAT_ANKLE, qvel_noise: float = 0.01, clearance_tol: float = 0.0) -> None:
        for key, value in (("qvel_noise", qvel_noise), ("clearance_tol", clearance_tol)):
            number("full_body_jump", key, value, minimum=0.0)  # finite, >= 0, names the parameter
        fb.squat_targets(theta_an)  # validates
        self.theta_an, self.qvel_noise, self.clearance_tol = float(theta_an), float(qvel_noise), float(clearance_tol)
        super().__init__()

    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        add_sensors(spec)

    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        super().bind(model, body)
        self._qadr, self._dadr = controlled_addresses(model, body.joints)
        self._sl = sensor_slices(model)
        self._radii = foot_radii(model)
        self._g = float(np.linalg.norm(model.opt.gravity))
        self.start_qpos = grounded_qpos(model, fb.squat_qpos(model, fb.squat_targets(self.theta_an)))

    def trajectory_cost(self, com_pos, com_vel, clearance, **kwargs):
        """:func:`jump_cost` with this task's gravity and lift-off threshold."""
        return jump_cost(
            com_pos, com_vel, clearance, **{"gravity": self._g, "clearance_tol": self.clearance_tol, **kwargs}
        )

    def episode_cost(self, traj, model: mujoco.MjModel):
        """The cost of batched rollouts, from their COM and foot sensors (``traj.sensordata``)."""
        s, sl = traj.sensordata, self._sl
        clearance = foot_clearance(s[:, 1:, sl["feet"]], self._radii)
        return self.trajectory_cost(
            s[:, 1:, sl["com_pos"]], s[:, 1:, sl["com_vel"]], clearance, com0=s[:, 0, sl["com_pos"]]
        )

    def reset(self, model, data, rng) -> None:
        data.qpos[:] = self.start_qpos
        data.qvel[:] = 0.0
        if self.qvel_noise > 0:
            data.qvel[self._dadr] = rng.normal(0.0, self.qvel_noise, size=self._dadr.size)

    def obs_terms(self) -> list[ObsTerm]:
        return [ObsTerm("com_position", 3), ObsTerm("com_velocity", 3)]

    def observe(self, model, data) -> list[np.ndarray]:
        return [data.sensordata[self._sl["com_pos"]], data.sensordata[self._sl["com_vel"]]]

    def step_info(self, model, data, traj) -> dict:
        clearance = foot_clearance(traj.sensordata[0, 1:, self._sl["feet"]], self._radii)
        air = (clearance > self.clearance_tol).all(-1)
        return {
            "com_height": float(data.sensordata[self._sl["com_pos"]][2]),
            "airborne": bool(air[-1]),
            "lifted_off": bool(air.any()),
            "jump_height": -self._totals.get("height", 0.0),
        }
