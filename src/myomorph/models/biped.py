"""The planar Biped (paper Suppl. B; OpenSim gait10dof18musc segment data, CC BY 3.0).

``biped()`` returns the :class:`BodyModel`; the module constants state the model's facts, which
the tests check against the compiled model. The MJCF (``assets/biped.xml``) documents frames,
ranges, contacts and the choices made (ankle range, gravity, collisions).

Standing is qpos0: every joint at 0, pelvis origin ``STANDING_PELVIS_HEIGHT`` above the floor,
soles on the floor.
"""

from __future__ import annotations

import numpy as np

from myomorph.models.base import ASSETS, BodyModel

#: physics steps per control step (0.002 s x 5 = 0.01 s control)
FRAME_SKIP = 5
#: the controlled hinges in action order (REFERENCE §7's order)
JOINTS = ("lumbar", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")
#: the planar root: slide up, slide forward, pitch
ROOT_JOINTS = ("pelvis_ty", "pelvis_tx", "pelvis_tilt")
#: the knee slides that follow the knee angle (equality constraints)
KNEE_SLIDES = {"knee_r": ("knee_tx_r", "knee_ty_r"), "knee_l": ("knee_tx_l", "knee_ty_l")}
#: left joint -> right joint whose command it copies
MIRROR = {"hip_l": "hip_r", "knee_l": "knee_r", "ankle_l": "ankle_r"}
#: named sites: termination heights, torso frame, heels
SITES = {
    "skull": "skull",
    "pelvis": "pelvis",
    "torso": "torso",
    "tibia_r": "tibia_r",
    "tibia_l": "tibia_l",
    "heel_r": "heel_r",
    "heel_l": "heel_l",
}
#: the bodies whose geoms touch the ground as feet, per side
FEET = {"r": ("calcn_r", "toes_r"), "l": ("calcn_l", "toes_l")}
#: the root body (its subtree is the whole biped)
ROOT_BODY = "pelvis"
#: the tracking camera
CAMERA = "track"

#: joint ranges (rad); the ankle's is OpenSim's, 0 = foot flat with a vertical shank
RANGES = {
    "lumbar": (-1.2708, 1.7708),
    "hip_r": (-2.0944, 1.5944),
    "knee_r": (-2.0944, 0.174533),
    "ankle_r": (-1.5708, 1.5708),
    "hip_l": (-2.0944, 1.5944),
    "knee_l": (-2.0944, 0.174533),
    "ankle_l": (-1.5708, 1.5708),
}

#: segment masses (kg), OpenSim gait10dof18musc
SEGMENT_MASSES = {
    "pelvis": 11.777,
    "femur": 9.3014,
    "tibia": 3.7075,
    "talus": 0.1,
    "calcn": 1.25,
    "toes": 0.2166,
    "torso": 34.2366,
}
#: total mass (kg): pelvis + torso + 2 legs
TOTAL_MASS = 75.1646
#: standing heights above the floor (m)
STANDING_PELVIS_HEIGHT = 0.946
STANDING_COM_HEIGHT = 0.9687
STANDING_HEAD_TOP = 1.68
STANDING_SKULL_HEIGHT = 1.58
STANDING_TIBIA_HEIGHT = 0.2975

#: knee translations (parent frame, m) as polynomials in the knee angle q, lowest order first:
#: t1 (forward) and t2 (up), REFERENCE §4's fit of OpenSim's splines
KNEE_TX_COEFFS = (-0.00363925, -0.00626677, 0.00280689, 0.00134038, -0.000677624)
KNEE_TY_COEFFS = (-0.395713, 0.00341345, -0.00558653, 0.000669664, 0.000567409)


def knee_translation(q) -> tuple[np.ndarray, np.ndarray]:
    """The tibia origin in the femur frame, (t1 forward, t2 up) in m, at knee angle(s) ``q``."""
    q = np.asarray(q, dtype=float)
    t1 = sum(c * q**k for k, c in enumerate(KNEE_TX_COEFFS))
    t2 = sum(c * q**k for k, c in enumerate(KNEE_TY_COEFFS))
    return t1, t2


def biped() -> BodyModel:
    """The planar Biped: 7 controlled hinges (``JOINTS``), timestep 0.002 s, control every 0.01 s."""
    return BodyModel(
        xml_path=ASSETS / "biped.xml",
        joints=JOINTS,
        sites=dict(SITES),
        frame_skip=FRAME_SKIP,
        mirror=dict(MIRROR),
    )
