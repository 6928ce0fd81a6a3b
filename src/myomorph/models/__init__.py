"""Body models: MJCF scenes with joints and bodies but no actuators (a morphology adds them)."""

from myomorph.models.base import BodyModel
from myomorph.models.arm import arm_mujoco
from myomorph.models.arm_hill import arm_hill
from myomorph.models.biped import biped
from myomorph.models.full_body import full_body

__all__ = ["BodyModel", "arm_hill", "arm_mujoco", "biped", "full_body"]
