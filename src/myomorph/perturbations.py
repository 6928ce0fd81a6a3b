"""Perturbations applied to a model before compile: loads a policy or controller never saw.

Each is a small, picklable object with ``apply(spec)``, passed to an env as
``perturbations=[...]`` (``gym.make(id, perturbations=[AddedMass("forearm", 1.0)])``) or put on
an existing env with the :class:`Perturbed` wrapper, so the same task and morphology run with
and without it:

* :class:`AddedMass` / :func:`dynamic_load`: extra mass fixed to a body (the hand, the forearm);
* :class:`ChaoticLoad`: a ball swinging on a cable from the hand;
* :class:`RandomForces`: random generalised forces on chosen joints at random control steps
  (driven by :class:`Perturbed` while stepping, not a model edit);
* :class:`HipForce`: a force on the pelvis during a time window (paper Fig. 9), applied by the
  env itself while stepping (``timed_force``), so a plant built with ``perturbations=[...]``
  feels it and a prediction model built without it does not.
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
        i2 = np.eye(3) * 0.4 * m2 * self.radius**2  # the sphere about its own centre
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


def dynamic_load(
    mass: float = 1.5, body: str = "forearm", pos: tuple[float, float, float] = (0.5, 0.0, 0.0)
) -> AddedMass:
    """The paper's "dynamic load": extra mass at the hand (default +1.5 kg at the arm's tip)."""
    return AddedMass(body, mass, pos)


class Perturbed(gym.Wrapper):
    """Wrap a myomorph env so that it runs with perturbations its policy never saw.

    The wrapped env is rebuilt from its own constructor arguments with the perturbations added
    (a model edit needs a recompile), so ``Perturbed(gym.make(id), ChaoticLoad(mass=1.0))`` is
    the same task, morphology and settings, loaded. Perturbations that act while stepping
    (:class:`RandomForces`) are driven by this wrapper around every step; their drivers are in
    ``self.drivers`` and take a child of the env's random stream at every seeded reset.
    """

    def __init__(self, env: gym.Env, *perturbations) -> None:
        # a myomorph env records its constructor arguments, perturbations included (duck-typed:
        # this module sits below myomorph.envs and does not import it)
        inner = env.unwrapped
        init_args = getattr(inner, "_init_args", None)
        if not isinstance(init_args, dict) or "perturbations" not in init_args:
            raise TypeError(f"Perturbed wraps myomorph envs, got {type(inner).__name__}")
        runtime = tuple(p for p in perturbations if hasattr(p, "driver"))
        edits = tuple(p for p in perturbations if not hasattr(p, "driver"))
        args = dict(init_args)
        args["perturbations"] = tuple(args.get("perturbations", ())) + edits
        rebuilt = type(inner)(**args)
        if env.spec is not None and env.spec.max_episode_steps:
            rebuilt = gym.wrappers.TimeLimit(rebuilt, env.spec.max_episode_steps)
        super().__init__(rebuilt)
        self.perturbations = tuple(perturbations)
        self.drivers = [p.driver(rebuilt.unwrapped.model, tuple(rebuilt.unwrapped.body.joints)) for p in runtime]
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        out = self.env.reset(seed=seed, options=options)
        if seed is not None or not self._seeded:
            for driver in self.drivers:
                driver.seed(self.env.unwrapped.np_random)
            self._seeded = True
        return out

    def step(self, action):
        if not self.drivers:
            return self.env.step(action)
        data = self.env.unwrapped.data
        for driver in self.drivers:
            driver.before_step(data)
        try:
            return self.env.step(action)
        finally:
            for driver in reversed(self.drivers):
                driver.after_step(data)


_DOFS_OF = {
    int(mujoco.mjtJoint.mjJNT_FREE): 6,
    int(mujoco.mjtJoint.mjJNT_BALL): 3,
    int(mujoco.mjtJoint.mjJNT_SLIDE): 1,
    int(mujoco.mjtJoint.mjJNT_HINGE): 1,
}


@dataclass(frozen=True)
class RandomForces:
    """Random pushes (paper Fig. 10): at each control step, with probability ``p``, a generalised
    force drawn from N(0, sigma^2) on every chosen degree of freedom, for that control step only.

    The force goes through ``data.qfrc_applied`` for all physics steps of the control step and is
    removed afterwards (N m on hinges, N on slides). One Bernoulli draw per control step decides
    whether all chosen dofs are pushed (each with its own normal draw). The random stream is a
    child of the env's own generator (``np_random.spawn``), taken at every seeded reset, so a
    seeded run is reproducible and the env's own draws (initial states) are unchanged.

    It acts during stepping, so it is used through the wrapper:
    ``Perturbed(gym.make(id), RandomForces(p=0.05, sigma=100.0, joints=("hip", "knee", "ankle")))``.

    Args:
        p: probability of a push per control step, in [0, 1].
        sigma: standard deviation of each force component (>= 0).
        joints: joint names (any joint of the model) or prefixes of controlled joints (``"hip"``
            matches ``hip_r`` and ``hip_l``, ``"knee"`` the knee hinges but not the Biped's knee
            slides); None means the body's controlled joints.
        root: also push the root body's own joints (a planar or free root), e.g. the Biped's
            pelvis translations and tilt (paper Suppl. D).
    """

    p: float = 0.05
    sigma: float = 100.0
    joints: tuple[str, ...] | None = None
    root: bool = False

    def __post_init__(self) -> None:
        if not 0.0 <= self.p <= 1.0:
            raise ValueError(f"RandomForces: p must be a probability in [0, 1], got {self.p!r}")
        if not (np.isfinite(self.sigma) and self.sigma >= 0):
            raise ValueError(f"RandomForces: sigma must be finite and >= 0, got {self.sigma!r}")
        if self.joints is not None:
            if isinstance(self.joints, str) or not all(isinstance(j, str) for j in self.joints):
                raise ValueError(f"RandomForces: joints must be a tuple of joint names, got {self.joints!r}")
            object.__setattr__(self, "joints", tuple(self.joints))

    def apply(self, spec: mujoco.MjSpec) -> None:
        raise ValueError(
            "RandomForces acts during stepping, not on the model: wrap the env instead, "
            "Perturbed(env, RandomForces(...))"
        )

    def dofs(self, model: mujoco.MjModel, controlled: tuple[str, ...]) -> np.ndarray:
        """The dof indices this perturbation pushes in ``model`` (controlled: the body's joints)."""
        names = [model.joint(j).name for j in range(model.njnt)]
        chosen: list[int] = []
        for key in self.joints if self.joints is not None else controlled:
            hits = [j for j, n in enumerate(names) if n == key] or [
                j for j, n in enumerate(names) if n in controlled and n.startswith(key)
            ]
            if not hits:
                raise ValueError(
                    f"RandomForces: the model has no joint {key!r} and no controlled joint starting with it"
                )
            chosen += [j for j in hits if j not in chosen]
        if self.root:
            if not controlled:
                raise ValueError("RandomForces: root=True needs a body with controlled joints")
            body = model.jnt_bodyid[model.joint(controlled[0]).id]
            while model.body_parentid[body] != 0:
                body = model.body_parentid[body]
            roots = [j for j in range(model.njnt) if model.jnt_bodyid[j] == body and names[j] not in controlled]
            if not roots:
                raise ValueError(
                    f"RandomForces: root=True, but the root body {model.body(body).name!r} "
                    "has no uncontrolled joints (it is fixed to the world)"
                )
            chosen += [j for j in roots if j not in chosen]
        out = []
        for j in chosen:
            start = model.jnt_dofadr[j]
            out += range(start, start + _DOFS_OF[int(model.jnt_type[j])])
        return np.array(out, dtype=int)

    def driver(self, model: mujoco.MjModel, controlled: tuple[str, ...]) -> "RandomForceDriver":
        """The per-env state that applies the pushes (one per env; see :class:`RandomForceDriver`)."""
        return RandomForceDriver(self, self.dofs(model, controlled))


class RandomForceDriver:
    """Applies a :class:`RandomForces` to one env: ``seed``, then ``before_step`` / ``after_step``
    around every control step.

    Attributes:
        dofs: the pushed dof indices.
        force: the force applied on the last control step (zeros when there was no push).
        pushes: number of control steps with a push since the last seed.
        steps: number of control steps since the last seed.
    """

    def __init__(self, forces: RandomForces, dofs: np.ndarray) -> None:
        self.forces, self.dofs = forces, dofs
        self.rng = np.random.default_rng()
        self.force = np.zeros(dofs.size)
        self.pushes = self.steps = 0
        self._saved = np.zeros(dofs.size)

    def seed(self, parent: np.random.Generator) -> None:
        """Take a fresh child stream of ``parent`` (the env's generator; its state is untouched)."""
        self.rng = parent.spawn(1)[0]
        self.pushes = self.steps = 0

    def before_step(self, data: mujoco.MjData) -> None:
        """Draw this control step's push and add it to ``qfrc_applied``."""
        self.steps += 1
        if self.rng.random() < self.forces.p:
            self.force = self.rng.normal(0.0, self.forces.sigma, size=self.dofs.size)
            self.pushes += 1
        else:
            self.force = np.zeros(self.dofs.size)
        self._saved = data.qfrc_applied[self.dofs].copy()
        data.qfrc_applied[self.dofs] = self._saved + self.force

    def after_step(self, data: mujoco.MjData) -> None:
        """Remove the push (restore ``qfrc_applied`` as it was before the step)."""
        data.qfrc_applied[self.dofs] = self._saved


@dataclass(frozen=True)
class HipForce:
    """A world-frame force on a body (default the pelvis) for ``start <= t < stop`` (paper Fig. 9).

    The env applies it while stepping (``MorphologyEnv`` calls :meth:`timed_force` once and
    the driver around every control step): during each control step that starts inside the
    window the force is added to the body's ``xfrc_applied`` at its centre of mass, and removed
    after it. The window's ends should be multiples of the control step (the default
    0.45..0.5 s is 5 steps of 10 ms). It is not a model edit: ``apply`` only checks the body.
    Batched simulators (``mujoco.rollout``, the Hill batch) do not apply it; they refuse envs
    that carry one.

    The paper gives F_pert's size and direction only in its figure; our grid
    (``fig9_squat_mpc_force``): forward, backward and downward, 150 to 600 N (an impulse of 7.5
    to 30 N s, 0.1 to 0.4 m/s on the 75 kg body).

    Args:
        force: (Fx, Fy, Fz) in N, world frame (x forward, y left, z up).
        body: the body pushed.
        start, stop: the window (s of simulated time since reset).
    """

    force: tuple[float, float, float] = (300.0, 0.0, 0.0)
    body: str = "pelvis"
    start: float = 0.45
    stop: float = 0.5

    def __post_init__(self) -> None:
        f = np.asarray(self.force, dtype=float)
        if f.shape != (3,) or not np.isfinite(f).all():
            raise ValueError(f"HipForce: force must be a finite (Fx, Fy, Fz), got {self.force!r}")
        object.__setattr__(self, "force", tuple(float(x) for x in f))
        if not (np.isfinite(self.start) and np.isfinite(self.stop) and 0 <= self.start < self.stop):
            raise ValueError(f"HipForce: need 0 <= start < stop, got start={self.start!r}, stop={self.stop!r}")

    def apply(self, spec: mujoco.MjSpec) -> None:
        if spec.body(self.body) is None:
            raise ValueError(f"HipForce: the model has no body {self.body!r}")

    def timed_force(self, model: mujoco.MjModel) -> "TimedForceDriver":
        """The driver the env calls around every control step."""
        return TimedForceDriver(self, model.body(self.body).id)


class TimedForceDriver:
    """Applies a :class:`HipForce` to one env: ``before_step`` / ``after_step`` around each control step.

    Attributes:
        active: whether the force acted on the last control step.
    """

    def __init__(self, force: HipForce, body: int) -> None:
        self.spec, self.body = force, body
        self._force = np.asarray(force.force, dtype=float)
        self._saved = np.zeros(3)
        self.active = False

    def before_step(self, data: mujoco.MjData) -> None:
        """Add the force if this control step starts inside the window (1e-9 s tolerance)."""
        t = float(data.time)
        self.active = self.spec.start - 1e-9 <= t < self.spec.stop - 1e-9
        self._saved = data.xfrc_applied[self.body, :3].copy()
        if self.active:
            data.xfrc_applied[self.body, :3] = self._saved + self._force

    def after_step(self, data: mujoco.MjData) -> None:
        """Restore ``xfrc_applied`` as it was before the step."""
        data.xfrc_applied[self.body, :3] = self._saved
