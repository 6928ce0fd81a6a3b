"""Simulation health: catch MuJoCo divergence instead of letting it reset silently.

MuJoCo resets the state when accelerations blow up (mjWARN_BADQACC) unless auto-reset is
disabled; a silently reset arm reports a plausible, wrong reward. :func:`disable_autoreset`
turns that off and :class:`HealthMonitor` reports any new divergence warning. MuJoCo raises those
itself whenever positions, velocities, controls or accelerations are NaN, infinite or larger
than mjMAXVAL, at every ``mj_step`` and ``mj_forward``; its counters are cumulative, so one
check after ``mj_step(..., nstep=k)`` sees a warning raised in any of the k physics steps.

MuJoCo's own bound (1e10) lets a blown-up state through for a step or more, so
:class:`StateBounds` adds one physical check, shared by the env and the batch simulators: every
limited joint within :data:`JOINT_MARGIN` of its range, every velocity under
:data:`MAX_VELOCITY`, every position under :data:`MAX_POSITION`, and all of them finite.
"""

from __future__ import annotations

import mujoco
import numpy as np

_WATCHED = {
    int(mujoco.mjtWarning.mjWARN_BADQPOS): "bad qpos (NaN, inf or huge positions)",
    int(mujoco.mjtWarning.mjWARN_BADQVEL): "bad qvel (NaN, inf or huge velocities)",
    int(mujoco.mjtWarning.mjWARN_BADQACC): "bad qacc (accelerations blew up)",
    int(mujoco.mjtWarning.mjWARN_BADCTRL): "bad ctrl (NaN, inf or huge controls)",
}
#: The mjtWarning ids that mean divergence (batch simulators watch the same ones).
WATCHED_WARNINGS = np.array(sorted(_WATCHED))


#: How far (rad or m) a limited joint may pass its range before the state counts as diverged.
#: MuJoCo's limits are soft, so a hard hit penetrates by a little; a whole radian is not physics.
JOINT_MARGIN = 1.0
#: The largest healthy speed of any degree of freedom (rad/s or m/s).
MAX_VELOCITY = 1e3
#: The largest healthy |position| of an unlimited coordinate (m, rad or quaternion entry).
MAX_POSITION = 1e8


class StateBounds:
    """The physical health check of a model's states (module docstring)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.low = np.full(model.nq, -MAX_POSITION)
        self.high = np.full(model.nq, MAX_POSITION)
        self.names = [""] * model.nq
        for j in range(model.njnt):
            adr = model.jnt_qposadr[j]
            kind = model.jnt_type[j]
            width = {int(mujoco.mjtJoint.mjJNT_FREE): 7, int(mujoco.mjtJoint.mjJNT_BALL): 4}.get(int(kind), 1)
            for k in range(adr, adr + width):
                self.names[k] = model.joint(j).name or f"joint {j}"
            if model.jnt_limited[j] and width == 1:
                lo, hi = model.jnt_range[j]
                self.low[adr], self.high[adr] = lo - JOINT_MARGIN, hi + JOINT_MARGIN

    def bad(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Where states are unhealthy: a bool array over the leading axes of (..., nq), (..., nv)."""
        with np.errstate(invalid="ignore"):
            ok = ((qpos >= self.low) & (qpos <= self.high)).all(-1) & (np.abs(qvel) <= MAX_VELOCITY).all(-1)
        return ~ok  # NaN fails every comparison, so it lands here too

    def describe(self, qpos: np.ndarray, qvel: np.ndarray) -> str | None:
        """What is wrong with one state, or None when it is healthy."""
        if not self.bad(qpos, qvel):
            return None
        out = ~((qpos >= self.low) & (qpos <= self.high))
        if out.any():
            k = int(np.argmax(out))
            return (
                f"state out of bounds: {self.names[k]} at {qpos[k]:.4g} (healthy {self.low[k]:.4g}..{self.high[k]:.4g})"
            )
        k = int(np.argmax(~(np.abs(qvel) <= MAX_VELOCITY)))
        return f"state out of bounds: velocity of dof {k} at {qvel[k]:.4g} (healthy |v| <= {MAX_VELOCITY:g})"


def disable_autoreset(model: mujoco.MjModel) -> None:
    """Keep a diverged state in place (so it can be detected) instead of resetting it."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)


class HealthMonitor:
    """Detect new MuJoCo divergence warnings since the last :meth:`mark` and, with a model,
    states outside :class:`StateBounds` (:meth:`check_state`)."""

    def __init__(self, model: mujoco.MjModel | None = None) -> None:
        self._number: np.ndarray | None = None
        self._total = 0
        self._bounds = StateBounds(model) if model is not None else None

    def mark(self, data: mujoco.MjData) -> None:
        """Remember the current warning counters (call after every reset)."""
        self._number = data.warning.number  # a live view into mjData
        self._total = int(self._number[WATCHED_WARNINGS].sum())

    def check(self, data: mujoco.MjData) -> str | None:
        """A description of what went wrong since the last mark, or None when healthy."""
        if self._number[WATCHED_WARNINGS].sum() == self._total:
            return None
        fired = [_WATCHED[i] for i in WATCHED_WARNINGS if data.warning.number[i]]
        return f"MuJoCo warning: {'; '.join(fired)} at t={data.time:.4f}s"

    def check_state(self, data: mujoco.MjData) -> str | None:
        """:meth:`check`, then the physical bounds of the state (needs the model)."""
        problem = self.check(data)
        if problem is None and self._bounds is not None:
            problem = self._bounds.describe(data.qpos, data.qvel)
            if problem is not None:
                problem = f"{problem} at t={data.time:.4f}s"
        return problem
