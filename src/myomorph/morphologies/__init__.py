"""Actuator morphologies: how a control signal becomes joint torque.

``make_morphology(name, **kwargs)`` builds one by registry name:

============== ========================================================== =========
name           what                                                       action
============== ========================================================== =========
torque         ideal torque, tau = tau_max u                               [-1, 1]
pd             PD position control toward a target angle                   [-1, 1]
lowpass-fast   torque through a first-order filter, dt = 0.01 s            [-1, 1]
lowpass-slow   the same with dt = 1.0 s                                    [-1, 1]
muscle         the paper's MuJoCo-style antagonistic muscle pair per joint [0, 1]
pd-gains       PD toward fixed targets, the gains are the action (OC)     [0, max]
============== ========================================================== =========

``muscle`` takes ``implementation="native"`` (default, MuJoCo actuators) or ``"reference"``
(NumPy, with ``curves`` and ``ablate``).
"""

from __future__ import annotations

from myomorph.morphologies.base import Morphology
from myomorph.terms import ObsTerm
from myomorph.morphologies.muscle import Muscle, MuscleParams
from myomorph.morphologies.muscle_reference import ReferenceMuscle, muscle_forces
from myomorph.morphologies.torque import PD, LowPassTorque, PDGains, Torque


def _muscle(implementation: str = "native", **kwargs) -> Morphology:
    if implementation == "native":
        return Muscle(**kwargs)
    if implementation == "reference":
        return ReferenceMuscle(**kwargs)
    raise ValueError(f"muscle: unknown implementation {implementation!r}; choose 'native' or 'reference'")


def _hill(**kwargs) -> Morphology:
    from myomorph.morphologies.hill import HillMuscle  # numba loads only when a Hill muscle is used

    return HillMuscle(**kwargs)


MORPHOLOGIES = {
    "torque": Torque,
    "pd": PD,
    "lowpass-fast": lambda **kw: LowPassTorque(dt=0.01, **kw),
    "lowpass-slow": lambda **kw: LowPassTorque(dt=1.0, **kw),
    "muscle": _muscle,
    "pd-gains": PDGains,
    "hill": _hill,
}


def make_morphology(name: str, symmetric: bool = False, **kwargs) -> Morphology:
    """Build a morphology by registry name.

    ``symmetric=True`` drives each left element of the body's ``mirror`` with its right twin's
    command (:attr:`Morphology.symmetric`); the other keyword arguments go to the morphology.

    Raises:
        ValueError: on an unknown name or a bad parameter (the message names it).
    """
    try:
        factory = MORPHOLOGIES[name]
    except KeyError:
        raise ValueError(f"unknown morphology {name!r}; known: {sorted(MORPHOLOGIES)}") from None
    try:
        morph = factory(**kwargs)
    except TypeError as err:
        raise ValueError(f"morphology {name!r}: {err}") from None
    if not isinstance(symmetric, bool):
        raise ValueError(f"morphology {name!r}: symmetric must be True or False, got {symmetric!r}")
    morph.name = name
    morph.symmetric = symmetric
    return morph


__all__ = [
    "MORPHOLOGIES",
    "Morphology",
    "ObsTerm",
    "Muscle",
    "MuscleParams",
    "ReferenceMuscle",
    "muscle_forces",
    "PD",
    "PDGains",
    "LowPassTorque",
    "Torque",
    "make_morphology",
]
