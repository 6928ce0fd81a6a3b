"""ArmHill: the paper's six-muscle two-link arm (Arm26 in demoa) with a ball, for OC/MPC tasks.

``arm_hill()`` gives the body (``assets/arm_hill.xml``: two hinges, six wrapped tendons, a 250 g
ball, 1 ms RK4 steps, control every 10 ms); the helpers read its sensors and states. Geometry,
parameter sources and the sensor timing of ``mujoco.rollout``: docs/models.md.
"""

from __future__ import annotations

import mujoco
import numpy as np

from myomorph.models.base import ASSETS, BodyModel

JOINTS = ("shoulder", "elbow")
TENDONS = ("SF", "SE", "EF", "EE", "BF", "BE")
SENSORS = ("shoulder_pos", "elbow_pos", "shoulder_vel", "elbow_vel", "ball_vel", "ball_pos", "hand_pos")
FRAME_SKIP = 10

L1, L2 = 0.31, 0.34  # m, shoulder-elbow and elbow-hand (PMC2784227 Table 1)
M1, M2 = 1.93, 1.52  # kg
I1, I2 = 0.04, 0.06  # kg m^2 about the centre of mass
BALL_MASS = 0.25  # kg (paper Suppl. D)
BALL_RADIUS = 0.05  # m
HAND_RADIUS = 0.04  # m, the hand sphere at the end of the forearm
BALL_START = (-1.0, 0.4, 0.0)  # m, ball centre at rest at t = 0

#: Constant moment arms of the published 6-muscle arm (PMC2784227 Table 1) in m, as
#: (shoulder, elbow), positive = flexing under tension. ``-ten_J`` of our tendons (the length
#: decrease per radian) has these signs everywhere in the joint range.
PUBLISHED_MOMENT_ARMS = {
    "SF": (0.0536, 0.0),
    "SE": (-0.0536, 0.0),
    "EF": (0.0, 0.0316),
    "EE": (0.0, -0.0267),
    "BF": (0.0386, 0.0427),
    "BE": (-0.0388, -0.0300),
}

#: Tendon (muscle-tendon unit) length ranges over the joint ranges in m, from a 25 x 25 grid,
#: widened by 1 mm. MuJoCo 4.0.1's own length-range computation converges on this model and
#: agrees (tests/test_armhill_model.py); these are here for an explicit ``lengthrange``.
TENDON_LENGTH_RANGE = {
    "SF": (0.1598, 0.3532),
    "SE": (0.1702, 0.3625),
    "EF": (0.1172, 0.2061),
    "EE": (0.1368, 0.2169),
    "BF": (0.3867, 0.6467),
    "BE": (0.4306, 0.6550),
}


def arm_hill() -> BodyModel:
    """The six-tendon two-link arm with a falling ball: 1 ms physics step, control every 0.01 s."""
    return BodyModel(
        xml_path=ASSETS / "arm_hill.xml",
        joints=JOINTS,
        sites={"hand": "hand"},
        tendons=TENDONS,
        frame_skip=FRAME_SKIP,
    )


def remove_ball(spec: mujoco.MjSpec) -> None:
    """Delete the ball and the sensors that read it from a spec (tasks without a ball).

    The remaining sensors keep their order: ``shoulder_pos``, ``elbow_pos``, ``shoulder_vel``,
    ``elbow_vel``, ``hand_pos``.
    """
    ball = spec.body("ball")
    if ball is None:
        return
    for sensor in list(spec.sensors):
        if sensor.objtype == mujoco.mjtObj.mjOBJ_BODY and sensor.objname == "ball":
            spec.delete(sensor)
    spec.delete(ball)


def hand_position(q: np.ndarray) -> np.ndarray:
    """Forward kinematics of the hand site, vectorised: q (..., 2) in rad -> (..., 3) in m."""
    q = np.asarray(q, dtype=float)
    s, e = q[..., 0], q[..., 0] + q[..., 1]
    x = L1 * np.cos(s) + L2 * np.cos(e)
    y = L1 * np.sin(s) + L2 * np.sin(e)
    return np.stack([x, y, np.zeros_like(x)], axis=-1)


def moment_arms(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Moment arms of the tendons about the arm's joints at the current state, (ntendon, 2) in m.

    Sign convention of the muscle literature: D = -dL/dq, positive when tension flexes the
    joint (a flexor shortens as the joint flexes). Needs ``mj_forward`` (or ``mj_fwdPosition``)
    to have run on ``data``.
    """
    jac = np.zeros((model.ntendon, model.nv))
    mujoco.mju_sparse2dense(jac, data.ten_J, model.ten_J_rownnz, model.ten_J_rowadr, model.ten_J_colind)
    dofs = [model.joint(j).dofadr[0] for j in JOINTS]
    return -jac[:, dofs]


def sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Where each sensor of :data:`SENSORS` that the model has lies in ``sensordata``."""
    out = {}
    for name in SENSORS:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sid >= 0:
            adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
            out[name] = slice(adr, adr + dim)
    return out


def _state_offsets(model: mujoco.MjModel, spec: int) -> dict[str, int]:
    """Offsets of time, qpos and qvel in a state vector of the given mjtState specification."""
    out, offset = {}, 0
    for bit, name in (
        (mujoco.mjtState.mjSTATE_TIME, "time"),
        (mujoco.mjtState.mjSTATE_QPOS, "qpos"),
        (mujoco.mjtState.mjSTATE_QVEL, "qvel"),
    ):
        if not spec & int(bit):
            raise ValueError(f"the state specification {spec} lacks {name}")
        out[name] = offset
        offset += mujoco.mj_stateSize(model, int(bit))
    return out


def state_samples(
    model: mujoco.MjModel,
    state: np.ndarray,
    frame_skip: int = FRAME_SKIP,
    spec: int = int(mujoco.mjtState.mjSTATE_FULLPHYSICS),
) -> dict[str, np.ndarray]:
    """The control-step samples of a ``mujoco.rollout`` state output.

    Args:
        model: the compiled model the rollout ran (any morphology's actuators).
        state: ``(B, nstep, nstate)`` from ``mujoco.rollout`` (rollout's default ``FULLPHYSICS``
            layout unless ``spec`` says otherwise); ``nstep`` a multiple of ``frame_skip``.
        frame_skip: physics steps per control step.

    Returns:
        ``time`` (B, T), ``q``, ``dq`` (B, T, 2), ``ball_pos``, ``ball_vel``, ``hand_pos``
        (B, T, 3), for the states after control steps 1..T (T = nstep / frame_skip), i.e. what the
        env observes after each ``step`` (no ball entries for a scene without the ball).
    """
    state = np.asarray(state)
    if state.ndim != 3 or state.shape[1] % frame_skip:
        raise ValueError(f"state must be (B, nstep, nstate) with nstep a multiple of {frame_skip}, got {state.shape}")
    off = _state_offsets(model, spec)
    picked = state[:, frame_skip - 1 :: frame_skip]
    qadr = [off["qpos"] + model.joint(j).qposadr[0] for j in JOINTS]
    vadr = [off["qvel"] + model.joint(j).dofadr[0] for j in JOINTS]
    q = picked[..., qadr]
    out = {"time": picked[..., off["time"]], "q": q, "dq": picked[..., vadr], "hand_pos": hand_position(q)}
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "ball") >= 0:
        ball = model.joint("ball")
        bq, bv = off["qpos"] + ball.qposadr[0], off["qvel"] + ball.dofadr[0]
        out["ball_pos"] = picked[..., bq : bq + 3]
        out["ball_vel"] = picked[..., bv : bv + 3]  # a free joint's linear velocity is in the world frame
    return out


def sensor_samples(
    model: mujoco.MjModel, sensordata: np.ndarray, frame_skip: int = FRAME_SKIP
) -> dict[str, np.ndarray]:
    """The control-step samples of a ``mujoco.rollout`` sensordata output.

    ``sensordata[:, i]`` describes the state after ``i`` physics steps, so the state after
    control step k is row ``k * frame_skip``: roll out ``T * frame_skip + 1`` physics steps to
    get T control steps. Returns ``q``, ``dq`` (B, T, 2) and ``ball_vel``, ``ball_pos``,
    ``hand_pos`` (B, T, 3), matching :func:`state_samples`.
    """
    sensordata = np.asarray(sensordata)
    if sensordata.ndim != 3 or sensordata.shape[1] < frame_skip + 1 or (sensordata.shape[1] - 1) % frame_skip:
        raise ValueError(
            f"sensordata must be (B, T * {frame_skip} + 1, nsensordata) (one physics step more than the "
            f"control steps need: rollout's sensors lag its states by one step), got {sensordata.shape}"
        )
    picked = sensordata[:, frame_skip::frame_skip]
    sl = sensor_slices(model)
    out = {
        "q": np.concatenate([picked[..., sl["shoulder_pos"]], picked[..., sl["elbow_pos"]]], axis=-1),
        "dq": np.concatenate([picked[..., sl["shoulder_vel"]], picked[..., sl["elbow_vel"]]], axis=-1),
        "hand_pos": picked[..., sl["hand_pos"]],
    }
    for name in ("ball_vel", "ball_pos"):
        if name in sl:
            out[name] = picked[..., sl[name]]
    return out


def hand_ball_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """Number of active contacts between the ball and the forearm or hand geoms."""
    ball = model.geom("ball").id
    arm = {model.geom("forearm").id, model.geom("hand").id}
    n = 0
    for c in data.contact[: data.ncon]:
        pair = {int(c.geom1), int(c.geom2)}
        if ball in pair and pair & arm:
            n += 1
    return n


def gravity_torque(q: np.ndarray, g: float = 9.81) -> np.ndarray:
    """The joint torques that hold the arm still at q against gravity (N m), closed form."""
    q = np.asarray(q, dtype=float)
    s, e = q[..., 0], q[..., 0] + q[..., 1]
    elbow = M2 * g * 0.5 * L2 * np.sin(e)
    shoulder = (M1 * 0.5 * L1 + M2 * L1) * g * np.sin(s) + elbow
    return np.stack([shoulder, elbow], axis=-1)


__all__ = [
    "BALL_MASS",
    "BALL_RADIUS",
    "BALL_START",
    "FRAME_SKIP",
    "HAND_RADIUS",
    "I1",
    "I2",
    "JOINTS",
    "L1",
    "L2",
    "M1",
    "M2",
    "PUBLISHED_MOMENT_ARMS",
    "SENSORS",
    "TENDONS",
    "TENDON_LENGTH_RANGE",
    "arm_hill",
    "gravity_torque",
    "hand_ball_contacts",
    "hand_position",
    "moment_arms",
    "remove_ball",
    "sensor_samples",
    "sensor_slices",
    "state_samples",
]
