"""The body domains. A new body is one module here and one line in :data:`DOMAINS`."""

from myomorph.envs.domains import arm_hill, arm_mujoco, biped, full_body

DOMAINS = (arm_mujoco.DOMAIN, arm_hill.DOMAIN, biped.DOMAIN, full_body.DOMAIN)

__all__ = ["DOMAINS"]
