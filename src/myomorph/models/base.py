"""The description of a body model that morphologies and tasks build on."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from myomorph.checks import number

ASSETS = Path(__file__).parent / "assets"


def packaged_asset(path: Path) -> Path:
    """``path`` re-rooted at this installation's :data:`ASSETS` when it names one of the
    package's own model files (``.../myomorph/models/assets/<file>``) and that file exists here;
    otherwise ``path`` unchanged.

    A checkpoint pickles the env's body with its absolute MJCF path. Resumed from another
    checkout (a run computed in a worktree, a ledger copied to another machine), that path
    would point into a directory that may no longer exist, or hold other code than the one
    resuming; the resuming code's own asset is the one its model must be built from."""
    package_dirs = ASSETS.parts[-3:]  # ("myomorph", "models", "assets")
    if path.parent.parts[-3:] == package_dirs and (ASSETS / path.name).is_file():
        return ASSETS / path.name
    return path


@dataclass(frozen=True)
class BodyModel:
    """An MJCF scene plus the names a morphology and a task need.

    The scene may hold any joints (a free or planar root, passive limbs); morphologies act only
    on the *controlled* joints, a named subset of its hinges.

    Attributes:
        xml_path: the MJCF file (no actuators).
        joints: the controlled hinge joints, in action order.
        sites: named sites tasks use (e.g. ``{"hand": "hand"}``).
        tendons: spatial tendons that tendon-driven morphologies act along.
        frame_skip: physics steps per control step.
        mirror: left element -> right element (joints or tendons) for symmetric commands: a
            morphology built with ``symmetric=True`` drives each left element with the command
            of its right twin, so only the others appear in the action.
    """

    xml_path: Path
    joints: tuple[str, ...]
    sites: dict[str, str] = field(default_factory=dict)
    tendons: tuple[str, ...] = ()
    frame_skip: int = 2
    mirror: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        elements = set(self.joints) | set(self.tendons)
        for left, right in self.mirror.items():
            if left not in elements or right not in elements:
                raise ValueError(f"mirror {left!r} -> {right!r}: both must be controlled joints or tendons")
            if right in self.mirror:
                raise ValueError(f"mirror target {right!r} is itself mirrored")

    def __setstate__(self, state: dict) -> None:
        # unpickled (a resumed checkpoint): a packaged MJCF is read from this installation
        state = {**state, "xml_path": packaged_asset(Path(state["xml_path"]))}
        for name, value in state.items():
            object.__setattr__(self, name, value)

    def spec(self, timestep: float | None = None) -> mujoco.MjSpec:
        """A fresh, editable MjSpec of the scene, optionally with another physics time step.

        Raises:
            ValueError: on a non-positive time step, or a controlled joint that is missing or
                not a hinge.
        """
        spec = mujoco.MjSpec.from_file(str(self.xml_path))
        if timestep is not None:
            spec.option.timestep = number("model", "timestep", timestep, positive=True)
        for name in self.joints:
            joint = spec.joint(name)
            if joint is None:
                raise ValueError(f"model {self.xml_path.name} has no joint {name!r}")
            if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
                raise ValueError(f"joint {name!r} is not a hinge; morphologies act on hinge joints")
        return spec


# Per-tendon fields of MjModel and the value that leaves a tendon without any effect: springs
# and dampers (linear, polynomial, yielding), friction, armature, limits, tendon state (plastic,
# slip), caps and an attached actuator. A field this MuJoCo version lacks is skipped; a field a
# later version adds is not listed, and a tendon that only it makes act would be judged inert
# (the bit-for-bit tests of tests/test_inert_tendons.py cover the shipped bodies only).
_NEUTRAL = (
    ("tendon_stiffness", 0),
    ("tendon_stiffnesspoly", 0),
    ("tendon_damping", 0),
    ("tendon_dampingpoly", 0),
    ("tendon_springyield", 0),
    ("tendon_frictionloss", 0),
    ("tendon_armature", 0),
    ("tendon_limited", 0),
    ("tendon_tensionref", 0),
    ("tendon_plasticadr", -1),
    ("tendon_slipadr", -1),
    ("tendon_capadr", -1),
    ("tendon_actuatorid", -1),
)


def inert_tendons(model: mujoco.MjModel) -> list[int]:
    """Ids of the tendons that cannot change ``model``'s motion or outputs: every field of
    :data:`_NEUTRAL` at its neutral value (no spring, damper, friction loss, armature, limit or
    tendon state), and no actuator, sensor or equality constraint that names them. MuJoCo
    still computes their paths (for spatial tendons the wrapping, the costliest part of a small
    model's position stage) at every stage of every physics step."""
    if model.ntendon == 0:
        return []
    tendon = mujoco.mjtObj.mjOBJ_TENDON
    named = set(model.actuator_trnid[model.actuator_trntype == mujoco.mjtTrn.mjTRN_TENDON, 0])
    named |= set(model.sensor_objid[model.sensor_objtype == tendon])
    named |= set(model.sensor_refid[model.sensor_reftype == tendon])
    eq = model.eq_type == mujoco.mjtEq.mjEQ_TENDON
    named |= set(model.eq_obj1id[eq]) | set(model.eq_obj2id[eq])
    acting = np.zeros(model.ntendon, dtype=bool)
    for name, neutral in _NEUTRAL:
        if hasattr(model, name):
            acting |= (np.asarray(getattr(model, name)).reshape(model.ntendon, -1) != neutral).any(axis=1)
    return [i for i in range(model.ntendon) if not acting[i] and i not in named]


def drop_inert_tendons(spec: mujoco.MjSpec) -> int:
    """Delete the :func:`inert_tendons` of ``spec`` (compiled once to find them); the motion of
    the compiled model is the same bit for bit (tested), only faster. Returns how many went.

    The env does this for morphologies that act at the joints (``Morphology.reads_tendons``
    False): the muscle paths of a tendon-driven body are dead weight for a torque motor. A spec
    without tendons (most bodies) is not compiled."""
    if not spec.tendons:
        return 0
    inert = inert_tendons(spec.compile())
    tendons = list(spec.tendons)
    for i in reversed(inert):
        spec.delete(tendons[i])
    return len(inert)
