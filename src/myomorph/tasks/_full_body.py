"""What the FullBody tasks (squat, jump) share: their sensors and their start postures.

:func:`add_sensors` adds, in this order, ``com_pos`` (3, the whole body's centre of mass,
``subtreecom`` of the pelvis, the root), ``com_vel`` (3, its linear velocity,
``subtreelinvel``) and ``foot_<sphere>`` (3 each, ``framepos`` of the ten foot contact spheres,
right foot first). A batched cost reads them from ``Trajectories.sensordata``
(:func:`sensor_slices`, :func:`foot_clearance`).

Foot contact is read from positions, not forces: a sphere touches the floor (z = 0, margin 0)
exactly when its bottom is below it, which is MuJoCo's own contact condition. Force sensors
(``touch``) would not do: they are computed in the acceleration stage, so they depend on the
control in effect, which ``mujoco.rollout`` and the env's step sample differently.

:func:`grounded_qpos` puts a posture's feet on the floor at the standing keyframe's static
penetration (1.4 mm), by moving the root vertically.
"""

from __future__ import annotations

import mujoco
import numpy as np

#: The contact spheres of the feet (five per foot), right foot first.
FOOT_SPHERES = tuple(
    f"{kind}_{side}{part}"
    for side in ("r", "l")
    for kind, part in (("heel", "_in"), ("heel", "_out"), ("ball", "_in"), ("ball", "_out"), ("toe", ""))
)
SENSORS = ("com_pos", "com_vel", *(f"foot_{g}" for g in FOOT_SPHERES))


def add_sensors(spec: mujoco.MjSpec) -> None:
    """Add the COM and foot sensors (module docstring) to a FullBody spec (idempotent)."""
    if spec.sensor("com_pos") is not None:
        return
    for name, kind in (
        ("com_pos", mujoco.mjtSensor.mjSENS_SUBTREECOM),
        ("com_vel", mujoco.mjtSensor.mjSENS_SUBTREELINVEL),
    ):
        s = spec.add_sensor()
        s.name, s.type, s.objtype, s.objname = name, kind, mujoco.mjtObj.mjOBJ_BODY, "pelvis"
    for g in FOOT_SPHERES:
        s = spec.add_sensor()
        s.name, s.type, s.objtype, s.objname = (
            f"foot_{g}",
            mujoco.mjtSensor.mjSENS_FRAMEPOS,
            mujoco.mjtObj.mjOBJ_GEOM,
            g,
        )


def sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """``com_pos``, ``com_vel`` (3 each) and ``feet`` (30: x, y, z of each foot sphere) in ``sensordata``."""

    def span(name):
        s = model.sensor(name)
        return int(s.adr[0]), int(s.adr[0] + s.dim[0])

    feet = [span(f"foot_{g}") for g in FOOT_SPHERES]
    if any(b[0] != a[1] for a, b in zip(feet, feet[1:])):
        raise ValueError("full body: the foot sensors are not contiguous in sensordata")
    return {
        "com_pos": slice(*span("com_pos")),
        "com_vel": slice(*span("com_vel")),
        "feet": slice(feet[0][0], feet[-1][1]),
    }


def foot_radii(model: mujoco.MjModel) -> np.ndarray:
    """The radius of each foot contact sphere (:data:`FOOT_SPHERES` order) [m]."""
    return np.array([model.geom(g).size[0] for g in FOOT_SPHERES])


def foot_clearance(feet: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Height of each sphere's bottom above the floor (..., 10) from the ``feet`` sensors (..., 30)."""
    return np.asarray(feet)[..., 2::3] - radii


def _lowest_contact(model: mujoco.MjModel, qpos: np.ndarray) -> float:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return min(float(data.geom_xpos[model.geom(g).id][2] - model.geom(g).size[0]) for g in FOOT_SPHERES)


def grounded_qpos(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """``qpos`` with the root moved vertically so its lowest foot contact sphere sinks into the
    floor as deep as the standing keyframe's (the static penetration)."""
    stand = model.key_qpos[model.key("stand").id]
    out = np.array(qpos, dtype=float)
    out[2] += _lowest_contact(model, stand) - _lowest_contact(model, out)
    return out


def controlled_addresses(model: mujoco.MjModel, joints) -> tuple[np.ndarray, np.ndarray]:
    """qpos and dof addresses of the controlled joints, in action order."""
    js = [model.joint(j) for j in joints]
    return np.array([j.qposadr[0] for j in js]), np.array([j.dofadr[0] for j in js])
