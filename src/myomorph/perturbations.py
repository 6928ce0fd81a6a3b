"""Perturbations applied to a model before compile: loads a policy or controller never saw.

Each is a small, picklable object with ``apply(spec)``, passed to an env as
``perturbations=[...]`` (``gym.make(id, perturbations=[AddedMass("forearm", 1.0)])``) or put on
an existing env with the :class:`Perturbed` wrapper, so the same task and morphology run with
and without it:

* :class:`AddedMass` / :func:`dynamic_load`: extra mass fixed to a body (the hand, the forearm);
* :class:`ChaoticLoad`: a ball swinging on a cable from the hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np


@dataclass(frozen=True)
class AddedMass:
    """A point-like mass fixed to a body (a small sphere without collisions).

    For a body whose inertia MuJoCo computes from its geoms, the sphere's mass joins them. For a
    body with an explicit ``<inertial>`` (MuJoCo then ignores geom masses), the sphere is
    composed into it here: new mass, centre of mass and inertia tensor (parallel-axis theorem).

    Args:
        body: the body to load (e.g. ``"forearm"``).
        mass: kg, positive.
        pos: position in the body frame (m); default the body frame's origin.
        radius: the sphere's radius (m), which sets its small own inertia.
    """

    body: str
    mass: float
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.02

    def __post_init__(self) -> None:
        if not self.mass > 0:
            raise ValueError(f"AddedMass: mass must be positive, got {self.mass!r}")
        if not self.radius > 0:
            raise ValueError(f"AddedMass: radius must be positive, got {self.radius!r}")

    def apply(self, spec: mujoco.MjSpec) -> None:
        body = spec.body(self.body)
        if body is None:
            raise ValueError(f"AddedMass: the model has no body {self.body!r}")
        geom = body.add_geom()
        geom.name = f"added_mass_{self.body}"
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [self.radius, 0, 0]
        geom.pos = list(self.pos)
        geom.contype = geom.conaffinity = 0
        geom.rgba = [0.3, 0.3, 0.3, 1.0]
        if body.explicitinertial:
            geom.mass = 0.0  # a marker only; the mass goes into the explicit inertial
            self._compose_into(body)
        else:
            geom.mass = float(self.mass)

    def _compose_into(self, body) -> None:
        m1, c1 = float(body.mass), np.asarray(body.ipos, dtype=float)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, np.asarray(body.iquat, dtype=float))
        rot = rot.reshape(3, 3)
        if np.isfinite(body.fullinertia[0]):
            xx, yy, zz, xy, xz, yz = body.fullinertia
            i1 = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        else:
            i1 = rot @ np.diag(body.inertia) @ rot.T  # in the body frame
        m2, c2 = float(self.mass), np.asarray(self.pos, dtype=float)
        i2 = np.eye(3) * 0.4 * m2 * self.radius ** 2  # the sphere about its own centre
        mass = m1 + m2
        com = (m1 * c1 + m2 * c2) / mass

        def shift(m, d):
            return m * (d @ d * np.eye(3) - np.outer(d, d))

        total = i1 + shift(m1, c1 - com) + i2 + shift(m2, c2 - com)
        principal, axes = np.linalg.eigh(total)  # MuJoCo stores principal moments and their frame
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, axes.flatten())
        body.mass = mass
        body.ipos = com
        body.iquat = quat
        body.inertia = principal


@dataclass(frozen=True)
class ChaoticLoad:
    """A ball hanging from a site on a cable: a load that swings (the paper's "chaotic load").

    The cable is a spatial tendon from ``site`` to the ball with only an upper length limit,
    so it pulls when taut and goes slack otherwise, like a rope (MuJoCo's soft limit lets it
    stretch by a few per cent under hard jerks; the limit is made as stiff as stays stable). The
    ball starts hanging
    straight "down" (along gravity) from the site, the cable taut, and collides with nothing.

    Defaults follow the paper's released code (sphere r 0.08 m of 2.14 kg on a 0.6 m cable);
    the paper text has r 0.12 m at density 1000 (7.2 kg). The supplementary sweeps use
    0.5 to 2 kg (30 N m) and 1 to 4 kg (60 N m).

    Args:
        mass: the ball's mass (kg).
        cable: the cable's length (m).
        radius: the ball's radius (m).
        site: where the cable is tied (default the hand).
        damping: the cable's damping (N s/m), which keeps the rope from ringing numerically.
    """

    mass: float = 2.14
    cable: float = 0.6
    radius: float = 0.08
    site: str = "hand"
    damping: float = 1.0

    def __post_init__(self) -> None:
        for key in ("mass", "cable", "radius"):
            if not getattr(self, key) > 0:
                raise ValueError(f"ChaoticLoad: {key} must be positive, got {getattr(self, key)!r}")

    def apply(self, spec: mujoco.MjSpec) -> None:
        anchor = spec.site(self.site)
        if anchor is None:
            raise ValueError(f"ChaoticLoad: the model has no site {self.site!r}")
        # where the site is at qpos0 and which way is down: compile a copy to ask MuJoCo
        probe = spec.copy().compile()
        data = mujoco.MjData(probe)
        mujoco.mj_forward(probe, data)
        start = data.site_xpos[probe.site(self.site).id].copy()
        g = np.asarray(probe.opt.gravity, dtype=float)
        down = g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, -1.0])
        ball = spec.worldbody.add_body()
        ball.name = "chaotic_load"
        ball.pos = list(start + down * self.cable)
        ball.add_freejoint()
        geom = ball.add_geom()
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [self.radius, 0, 0]
        geom.mass = float(self.mass)
        geom.contype = geom.conaffinity = 0
        geom.rgba = [0.4, 0.4, 0.4, 1.0]
        end = ball.add_site()
        end.name = "chaotic_load_site"
        cable = spec.add_tendon()
        cable.name = "cable"
        cable.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        cable.range = [0.0, self.cable]
        # the stiffest limit MuJoCo keeps stable: time constant two physics steps, critical damping
        cable.solref_limit = [2.0 * spec.option.timestep, 1.0]
        try:
            cable.damping = self.damping
        except TypeError:  # newer MuJoCo: damping coefficients as a 3-vector
            cable.damping = [self.damping, 0.0, 0.0]
        cable.wrap_site(self.site)
        cable.wrap_site("chaotic_load_site")


def dynamic_load(mass: float = 1.5, body: str = "forearm", pos: tuple[float, float, float] = (0.5, 0.0, 0.0)) -> AddedMass:
    """The paper's "dynamic load": extra mass at the hand (default +1.5 kg at the arm's tip)."""
    return AddedMass(body, mass, pos)


class Perturbed(gym.Wrapper):
    """Wrap a myomorph env so that it runs with perturbations its policy never saw.

    The wrapped env is rebuilt from its own constructor arguments with the perturbations added
    (a model edit needs a recompile), so ``Perturbed(gym.make(id), ChaoticLoad(mass=1.0))`` is
    the same task, morphology and settings, loaded.
    """

    def __init__(self, env: gym.Env, *perturbations) -> None:
        # a myomorph env records its constructor arguments, perturbations included (duck-typed:
        # this module sits below myomorph.envs and does not import it)
        inner = env.unwrapped
        init_args = getattr(inner, "_init_args", None)
        if not isinstance(init_args, dict) or "perturbations" not in init_args:
            raise TypeError(f"Perturbed wraps myomorph envs, got {type(inner).__name__}")
        args = dict(init_args)
        args["perturbations"] = tuple(args.get("perturbations", ())) + tuple(perturbations)
        rebuilt = type(inner)(**args)
        if env.spec is not None and env.spec.max_episode_steps:
            rebuilt = gym.wrappers.TimeLimit(rebuilt, env.spec.max_episode_steps)
        super().__init__(rebuilt)
        self.perturbations = tuple(perturbations)
