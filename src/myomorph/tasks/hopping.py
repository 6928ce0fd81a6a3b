"""Periodic hopping with the planar Biped (paper Suppl. D, REFERENCE §7).

Reward per control step, as named terms:

    velocity     exp(max(0, min(v_clip, v_z))) - 1
    alive        alive_bonus (1) while the episode goes on, 0 on the step that ends it
    effort       -lambda_effort * mean(u^2)                 (lambda_effort = 1e-4)
    joint_limit  lambda_joint * leg_pain                    (lambda_joint = 1e-3)

v_z is the vertical velocity of the true centre of mass of the whole biped (MuJoCo's
``subtree_linvel`` of the root body; ``velocity="difference"`` uses the change of
``subtree_com`` over the control step instead, like the released code but with the true COM).
The paper's v_hat = min(10, 100 dz) with dz the COM rise over a 0.01 s step is v_z in m/s.
leg_pain = -(number of controlled joints within ``joint_margin`` (0.1 rad) of a limit). u is the
control vector the morphology received.

Termination (paper Suppl. D, with the released code's tibia threshold): skull site below 0.3 m,
pelvis site below 0.2 m, either tibia site (centre of mass of the shank) below 0.12 m, or the torso
angle outside (-0.88, 1.22) rad. The torso angle is the pitch of the torso's own frame from the
vertical, positive leaning forward (toward +x): 0 when standing upright, so the limits allow 70
deg forward and 50 deg backward. Standing heights: skull 1.58, pelvis 0.946, tibia 0.30 m (the
paper's tibia limit 0.3 m would end every standing episode).

Reset (``start``):

* ``"standing"`` (default): hips, knees and ankles drawn from U(noise * lo, noise * hi) of their
  ranges (noise 0.3), the left leg equal to the right, lumbar 0; the knee slides placed on their
  constraint; the body lowered or raised so its lowest point touches the floor; qvel 0; then
  ``settle_steps`` physics steps (100 = 0.2 s) with zero control.
* ``"free_fall"`` (the released code): the same joint draw with the pelvis at 1.5 m, then the same
  settling, so the episode starts in the air, falling.

The settling steps run ``mujoco.mj_step`` with ``ctrl = 0``: native morphologies (torque, PD,
MuJoCo-style muscle) see zero control; Python-stepped morphologies apply no force meanwhile.

Observation terms (after the env's joint and actuator terms; SI units, all of order 1):
``pelvis_height`` (1, m), ``pelvis_angle`` (1, rad, forward pitch), ``root_velocity``
(3: pelvis forward and vertical velocity m/s, forward pitch rate rad/s), ``head_position``
(2: skull x relative to the pelvis, skull height; m), ``torso_angle`` (1, rad), ``com_height``
(1, m), ``com_velocity`` (2: forward, vertical; m/s), ``foot_contact`` (2: right, left; 1 when
any geom of that foot touches the floor). Absolute forward position is not observed.

Info: ``com_height``, ``com_velocity`` (v_z, m/s), ``torso_angle``, ``pelvis_height``,
``fall`` (``""`` or the first condition that ended the episode: ``"skull"``, ``"pelvis"``,
``"tibia_r"``, ``"tibia_l"``, ``"torso_forward"``, ``"torso_backward"``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from myomorph.models.base import BodyModel
from myomorph.terms import ObsTerm
from myomorph.tasks.base import StepResult, Task

STARTS = ("standing", "free_fall")
VELOCITIES = ("com", "difference")


def _pitch(xmat: np.ndarray) -> float:
    """Forward pitch (rad) of a frame whose z axis is up at rest: positive when z leans to +x."""
    return math.atan2(float(xmat[2]), float(xmat[8]))


def _lowest_point(model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray) -> float:
    """The lowest z of the given geoms (capsules and spheres exactly, others by bounding sphere)."""
    low = math.inf
    for g in geoms:
        z = data.geom_xpos[g, 2]
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            reach = abs(data.geom_xmat[g, 8]) * model.geom_size[g, 1] + model.geom_size[g, 0]
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            reach = model.geom_size[g, 0]
        else:
            reach = model.geom_rbound[g]
        low = min(low, z - reach)
    return low


def satisfy_joint_equalities(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Place every joint coupled by an active joint equality on its polynomial (e.g. knee slides).

    MuJoCo's joint equality reads y - y0 = sum_i a_i (x - x0)^i with y = joint1, x = joint2 and
    y0, x0 their qpos0 values.
    """
    for i in range(model.neq):
        if model.eq_type[i] != mujoco.mjtEq.mjEQ_JOINT or not model.eq_active0[i]:
            continue
        a1 = model.jnt_qposadr[model.eq_obj1id[i]]
        if model.eq_obj2id[i] < 0:
            data.qpos[a1] = model.qpos0[a1] + model.eq_data[i, 0]
            continue
        a2 = model.jnt_qposadr[model.eq_obj2id[i]]
        x = data.qpos[a2] - model.qpos0[a2]
        data.qpos[a1] = model.qpos0[a1] + sum(model.eq_data[i, k] * x**k for k in range(5))


class Hopping(Task):
    """Hop as high and as often as possible without falling (the Biped's RL task).

    Args:
        start: ``"standing"`` (on the ground, default) or ``"free_fall"`` (released code); kept as
            ``start_mode`` (``Task.start`` is a hook).
        noise: the joint draw's fraction of each range (0.3).
        noise_joints: prefixes of the controlled joints that are drawn (hips, knees, ankles).
        symmetric: the left joints (``*_l``) copy the right ones' draw (``*_r``).
        settle_steps: physics steps of zero control after placing the body (100).
        free_fall_height: pelvis origin height of the free-fall start (m).
        velocity: ``"com"`` (subtree_linvel of the root) or ``"difference"`` (COM rise / step time).
        v_clip: upper clip of v_z inside the exponential (m/s).
        alive_bonus, lambda_effort, lambda_joint: reward weights (1, 1e-4, 1e-3).
        joint_margin: distance to a limit (rad) that counts as leg pain.
        skull_min, pelvis_min, tibia_min: termination heights (m).
        torso_limits: allowed torso angle (rad), (backward, forward) = (-0.88, 1.22).
        root_body: the body whose subtree is the whole biped.
        feet: per side, the bodies whose geoms make up that foot.
        max_episode_steps: episode length in control steps (1000).
    """

    name = "hopping"

    def __init__(
        self,
        start: str = "standing",
        noise: float = 0.3,
        noise_joints: tuple[str, ...] = ("hip", "knee", "ankle"),
        symmetric: bool = True,
        settle_steps: int = 100,
        free_fall_height: float = 1.5,
        velocity: str = "com",
        v_clip: float = 10.0,
        alive_bonus: float = 1.0,
        lambda_effort: float = 1e-4,
        lambda_joint: float = 1e-3,
        joint_margin: float = 0.1,
        skull_min: float = 0.3,
        pelvis_min: float = 0.2,
        tibia_min: float = 0.12,
        torso_limits: tuple[float, float] = (-0.88, 1.22),
        root_body: str = "pelvis",
        feet: dict[str, tuple[str, ...]] | None = None,
        max_episode_steps: int = 1000,
    ) -> None:
        if start not in STARTS:
            raise ValueError(f"hopping: unknown start {start!r}; choose from {list(STARTS)}")
        if velocity not in VELOCITIES:
            raise ValueError(f"hopping: unknown velocity {velocity!r}; choose from {list(VELOCITIES)}")
        if not 0.0 <= noise <= 1.0:
            raise ValueError(f"hopping: noise must be in [0, 1], got {noise!r}")
        if not (isinstance(settle_steps, (int, np.integer)) and settle_steps >= 0):
            raise ValueError(f"hopping: settle_steps must be a non-negative integer, got {settle_steps!r}")
        if not v_clip > 0:
            raise ValueError(f"hopping: v_clip must be positive, got {v_clip!r}")
        if not joint_margin >= 0:
            raise ValueError(f"hopping: joint_margin must be non-negative, got {joint_margin!r}")
        lo, hi = torso_limits
        if not lo < 0 < hi:
            raise ValueError(f"hopping: torso_limits must bracket 0 (upright), got {torso_limits!r}")
        if not (isinstance(max_episode_steps, (int, np.integer)) and max_episode_steps >= 1):
            raise ValueError(f"hopping: max_episode_steps must be a positive integer, got {max_episode_steps!r}")
        self.start_mode, self.noise, self.noise_joints = start, float(noise), tuple(noise_joints)
        self.symmetric, self.settle_steps = bool(symmetric), int(settle_steps)
        self.free_fall_height, self.velocity, self.v_clip = float(free_fall_height), velocity, float(v_clip)
        self.alive_bonus, self.lambda_effort, self.lambda_joint = alive_bonus, lambda_effort, lambda_joint
        self.joint_margin = float(joint_margin)
        self.skull_min, self.pelvis_min, self.tibia_min = skull_min, pelvis_min, tibia_min
        self.torso_limits = (float(lo), float(hi))
        self.root_body = root_body
        self.feet = dict(feet) if feet is not None else {"r": ("calcn_r", "toes_r"), "l": ("calcn_l", "toes_l")}
        self.max_episode_steps = int(max_episode_steps)
        self._prev = np.array([math.nan, math.nan])  # (COM height, time) of the last observation

    # --- binding ---------------------------------------------------------------------------
    def bind(self, model: mujoco.MjModel, body: BodyModel) -> None:
        for key in ("skull", "pelvis", "torso", "tibia_r", "tibia_l"):
            if key not in body.sites:
                raise ValueError(f"hopping: the body model names no {key!r} site")
        site = lambda key: model.site(body.sites[key]).id  # noqa: E731
        self._skull, self._pelvis, self._torso = site("skull"), site("pelvis"), site("torso")
        self._tibiae = (site("tibia_r"), site("tibia_l"))
        self._root = model.body(self.root_body).id
        root_joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] == self._root]
        kinds = {int(model.jnt_type[j]): j for j in root_joints}
        slides = [j for j in root_joints if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
        vertical = [j for j in slides if abs(model.jnt_axis[j, 2]) > 0.5]
        forward = [j for j in slides if abs(model.jnt_axis[j, 0]) > 0.5]
        if not vertical or not forward:
            raise ValueError(
                f"hopping: the root body {self.root_body!r} needs a planar root (a vertical and a forward slide joint)"
            )
        self._root_z, self._root_x = vertical[0], forward[0]
        self._root_hinge = kinds.get(int(mujoco.mjtJoint.mjJNT_HINGE))
        joints = [model.joint(name) for name in body.joints]
        self._qadr = np.array([j.qposadr[0] for j in joints])
        self._lo = np.array([j.range[0] for j in joints])
        self._hi = np.array([j.range[1] for j in joints])
        self._limited = np.array([bool(model.jnt_limited[j.id]) for j in joints])
        drawn = [i for i, name in enumerate(body.joints) if name.startswith(self.noise_joints)]
        self._drawn = np.array(drawn, dtype=int)
        index = {name: i for i, name in enumerate(body.joints)}
        self._mirror = [
            (i, index[body.joints[i][:-2] + "_r"])
            for i in drawn
            if self.symmetric and body.joints[i].endswith("_l") and body.joints[i][:-2] + "_r" in index
        ]
        self._body_geoms = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] != 0])
        self._floor = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] == 0])
        self._foot_of_geom = np.full(model.ngeom, -1)
        for side, bodies in enumerate(self.feet.values()):
            for name in bodies:
                bid = model.body(name).id
                self._foot_of_geom[model.geom_bodyid == bid] = side
        self._is_floor = np.zeros(model.ngeom, dtype=bool)
        self._is_floor[self._floor] = True

    # --- reset -----------------------------------------------------------------------------
    def reset(self, model, data, rng) -> None:
        q = np.zeros(len(self._qadr))
        for i in self._drawn:
            q[i] = rng.uniform(self.noise * self._lo[i], self.noise * self._hi[i])
        for left, right in self._mirror:
            q[left] = q[right]
        data.qpos[self._qadr] = q
        satisfy_joint_equalities(model, data)
        data.qvel[:] = 0.0
        zadr = model.jnt_qposadr[self._root_z]
        mujoco.mj_kinematics(model, data)
        if self.start_mode == "standing":
            data.qpos[zadr] -= _lowest_point(model, data, self._body_geoms)
        else:
            data.qpos[zadr] = self.free_fall_height - model.body_pos[self._root, 2]
        data.ctrl[:] = 0.0
        if self.settle_steps:
            mujoco.mj_step(model, data, nstep=self.settle_steps)
        data.time = 0.0
        mujoco.mj_forward(model, data)
        self._prev = np.array([data.subtree_com[self._root, 2], data.time])

    # --- observation -----------------------------------------------------------------------
    def obs_terms(self) -> list[ObsTerm]:
        return [
            ObsTerm("pelvis_height", 1),
            ObsTerm("pelvis_angle", 1),
            ObsTerm("root_velocity", 3),
            ObsTerm("head_position", 2),
            ObsTerm("torso_angle", 1),
            ObsTerm("com_height", 1),
            ObsTerm("com_velocity", 2),
            ObsTerm("foot_contact", 2),
        ]

    def foot_contact(self, data) -> np.ndarray:
        """(right, left): 1.0 when any geom of that foot touches the floor."""
        out = np.zeros(2)
        n = data.ncon
        if n:
            g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
            side = np.where(
                self._is_floor[g1], self._foot_of_geom[g2], np.where(self._is_floor[g2], self._foot_of_geom[g1], -1)
            )
            out[side[side >= 0]] = 1.0
        return out

    def com_velocity(self, model, data) -> np.ndarray:
        """Velocity of the biped's centre of mass (m/s), from MuJoCo's subtree_linvel."""
        mujoco.mj_subtreeVel(model, data)
        return data.subtree_linvel[self._root]

    def observe(self, model, data) -> list[np.ndarray]:
        vcom = self.com_velocity(model, data)
        pelvis = data.site_xpos[self._pelvis]
        skull = data.site_xpos[self._skull]
        pitch_rate = -data.qvel[model.jnt_dofadr[self._root_hinge]] if self._root_hinge is not None else 0.0
        return [
            np.array([pelvis[2]]),
            np.array([_pitch(data.site_xmat[self._pelvis])]),
            np.array(
                [data.qvel[model.jnt_dofadr[self._root_x]], data.qvel[model.jnt_dofadr[self._root_z]], pitch_rate]
            ),
            np.array([skull[0] - pelvis[0], skull[2]]),
            np.array([_pitch(data.site_xmat[self._torso])]),
            np.array([data.subtree_com[self._root, 2]]),
            np.array([vcom[0], vcom[2]]),
            self.foot_contact(data),
        ]

    # --- reward and termination ------------------------------------------------------------
    def leg_pain(self, data) -> int:
        """Minus the number of controlled joints within ``joint_margin`` of a limit."""
        q = data.qpos[self._qadr]
        near = ((q - self._lo < self.joint_margin) | (self._hi - q < self.joint_margin)) & self._limited
        return -int(near.sum())

    def fall(self, data) -> str:
        """The first termination condition the state meets, or ``""``."""
        if data.site_xpos[self._skull, 2] < self.skull_min:
            return "skull"
        if data.site_xpos[self._pelvis, 2] < self.pelvis_min:
            return "pelvis"
        for name, sid in zip(("tibia_r", "tibia_l"), self._tibiae):
            if data.site_xpos[sid, 2] < self.tibia_min:
                return name
        angle = _pitch(data.site_xmat[self._torso])
        if angle > self.torso_limits[1]:
            return "torso_forward"
        if angle < self.torso_limits[0]:
            return "torso_backward"
        return ""

    def evaluate(self, model, data, control) -> StepResult:
        com_z = float(data.subtree_com[self._root, 2])
        if self.velocity == "com":
            vz = float(self.com_velocity(model, data)[2])
        else:
            dt = data.time - self._prev[1]
            vz = (com_z - self._prev[0]) / dt if dt > 0 else 0.0
        self._prev = np.array([com_z, data.time])
        fall = self.fall(data)
        terminated = bool(fall)
        terms = {
            "velocity": math.exp(max(0.0, min(self.v_clip, vz))) - 1.0,
            "alive": 0.0 if terminated else self.alive_bonus,
            "effort": -self.lambda_effort * float(control @ control) / max(control.size, 1),
            "joint_limit": self.lambda_joint * self.leg_pain(data),
        }
        info = {
            "com_height": com_z,
            "com_velocity": vz,
            "torso_angle": _pitch(data.site_xmat[self._torso]),
            "pelvis_height": float(data.site_xpos[self._pelvis, 2]),
            "fall": fall,
        }
        return StepResult(sum(terms.values()), terms, terminated, info)

    def get_state(self) -> np.ndarray:
        return self._prev.copy()

    def set_state(self, state: np.ndarray) -> None:
        self._prev = np.array(state, dtype=float)
