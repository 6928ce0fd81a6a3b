"""The interface every actuator morphology implements.

A morphology turns a control signal into joint torques. It edits the model spec before compile
(adding MuJoCo actuators where MuJoCo can do the work natively), owns any state MuJoCo does not
(``python_step`` morphologies), and reports its observation terms and per-actuator quantities.
Learners never look inside a morphology: they see an action space and the env.
"""

from __future__ import annotations

import abc
from typing import Protocol

import mujoco
import numpy as np

from myomorph.checks import numbers
from myomorph.models.base import BodyModel
from myomorph.terms import ObsTerm


class BatchKernel(Protocol):
    """What a Python-stepped morphology offers for batched open-loop simulation.

    ``Morphology.batch_kernel(datas)`` returns one, holding the morphology's state for P
    simulations (one ``MjData`` each); :class:`myomorph.envs.hill_batch.HillBatch` drives it,
    per physics step: MuJoCo's position and velocity stages, ``forces()``, the physics step,
    ``advance()``.
    """

    def set_controls(self, controls: np.ndarray) -> None:
        """Controls (P, n_actions) held from now on."""

    def forces(self) -> None:
        """Write each simulation's ``ctrl`` for the state its ``MjData`` holds."""

    def advance(self) -> None:
        """A physics step was taken."""

    def outputs(self) -> dict[str, np.ndarray]:
        """Per-actuator quantities (P, n) of the current state, e.g. ``force``, ``activation``."""


class Morphology(abc.ABC):
    """Base class for actuator morphologies.

    Lifecycle: ``build(spec, body)`` edits the spec; after compile ``bind(model, data)`` resolves
    ids (and may keep views into ``data``, whose arrays never move);
    per episode ``reset(model, data)``; per physics step, when ``python_step`` is true,
    ``update_forces``, ``mj_step``, ``after_physics_step``.

    Attributes:
        name: the registry name (``torque``, ``muscle``, ...).
        python_step: True when Python must run at every physics step (reference implementations,
            the Hill muscle); False when the compiled model alone simulates it, which also makes
            ``mujoco.rollout`` usable with ``ctrl = expand(action)``.
        symmetric: when True (``make_morphology(name, symmetric=True)``), each actuator on a
            left element of ``BodyModel.mirror`` takes the command of its right twin: the
            action (:meth:`command_bounds`) lists only the other actuators, in their order, and
            :meth:`expand` maps it to the full control of :meth:`action_bounds`.
        reads_tendons: whether the morphology acts along or reads the body's tendons. When
            False (the joint actuators: torque, PD, low-pass, the MuJoCo muscle pair), the env
            leaves out the tendons nothing in its model uses
            (:func:`~myomorph.models.base.drop_inert_tendons`): the same motion, bit for bit,
            without computing the muscle paths. Set it True on an instance to keep them (to
            draw them, or to read ``ten_length`` of a torque-driven body).
    """

    name: str = "base"
    python_step: bool = False
    symmetric: bool = False
    reads_tendons: bool = True

    def __init__(self) -> None:
        self._joints: tuple[str, ...] = ()
        self._joint_dof: np.ndarray = np.zeros(0, dtype=int)
        self._joint_qpos: np.ndarray = np.zeros(0, dtype=int)
        self._actuators: np.ndarray = np.zeros(0, dtype=int)
        self._command_index: np.ndarray | None = None  # set by configure_commands
        self._independent: np.ndarray | None = None

    # --- construction -------------------------------------------------------------------
    @abc.abstractmethod
    def build(self, spec: mujoco.MjSpec, body: BodyModel) -> None:
        """Add this morphology's actuators (and any other elements) to ``spec``."""

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Resolve joint, dof and actuator ids in the compiled model (slices where contiguous)."""
        self._joint_dof = fast_index([model.joint(j).dofadr[0] for j in self._joints])
        self._joint_qpos = fast_index([model.joint(j).qposadr[0] for j in self._joints])
        self._actuators = fast_index([model.actuator(n).id for n in self.actuator_names()])

    @abc.abstractmethod
    def actuator_names(self) -> list[str]:
        """Names of the MuJoCo actuators this morphology added, in action order."""

    # --- action ------------------------------------------------------------------------
    def command_names(self) -> list[str]:
        """Names of the entries of the full control vector (:meth:`action_bounds`), in order;
        the actuators' by default (the Hill muscle with constant lever arms: its muscles)."""
        return self.actuator_names()

    @abc.abstractmethod
    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the full control vector (one entry per actuator)."""

    def configure_commands(self, body: BodyModel) -> None:
        """Resolve the symmetric command map after :meth:`build` (a no-op unless ``symmetric``).

        The element of a control entry (:meth:`command_names`) is the controlled joint or tendon
        its name starts with; an entry on a left element of ``body.mirror`` takes the command of
        the entry named the same on the right element.

        Raises:
            ValueError: if ``symmetric`` is set but the body mirrors nothing, or an actuator's
                twin is missing.
        """
        self._command_index = None
        if not self.symmetric:
            return
        if not body.mirror:
            raise ValueError(f"{self.name}: symmetric=True needs a body with mirrored elements (BodyModel.mirror)")
        names = self.command_names()
        elements = sorted(set(body.joints) | set(body.tendons), key=len, reverse=True)
        source = []
        for name in names:
            element = next((e for e in elements if name == e or name.startswith(e + "_")), None)
            twin = name if element not in body.mirror else body.mirror[element] + name[len(element) :]
            if twin not in names:
                raise ValueError(f"{self.name}: actuator {name!r} has no mirrored twin {twin!r}")
            source.append(names.index(twin))
        independent = sorted(set(source))
        position = {full: k for k, full in enumerate(independent)}
        self._independent = np.array(independent, dtype=int)
        self._command_index = np.array([position[i] for i in source], dtype=int)

    def command_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the action the env exposes: :meth:`action_bounds`, less mirrored entries."""
        low, high = self.action_bounds()
        if self._command_index is None:
            return low, high
        return low[self._independent], high[self._independent]

    def expand(self, action: np.ndarray) -> np.ndarray:
        """The full control (last axis: one entry per actuator) of an action or batch of them."""
        return action if self._command_index is None else action[..., self._command_index]

    def apply_action(self, model: mujoco.MjModel, data: mujoco.MjData, action: np.ndarray) -> None:
        """Write the (validated, clipped) action into ``data`` for the next control interval."""
        data.ctrl[self._actuators] = action

    # --- state -------------------------------------------------------------------------
    def reset(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Reset any state MuJoCo does not hold (the default holds none)."""

    def update_forces(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Write Python-computed forces for the current state into ``data``.

        Called before every ``mj_step`` and before every ``mj_forward`` of a ``python_step``
        morphology, so that ``data`` always reports the forces of the state it holds.
        """

    def after_physics_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Advance Python-held state after ``mj_step`` (only for ``python_step`` morphologies)."""

    def get_state(self) -> np.ndarray:
        """Python-held state, for pickling and checkpoints (empty when MuJoCo holds it all)."""
        return np.zeros(0)

    def set_state(self, state: np.ndarray) -> None:
        """Restore what ``get_state`` returned."""

    #: True when :meth:`batch_kernel` returns a kernel (``myomorph.envs.batch`` then uses it).
    has_batch_kernel: bool = False

    def batch_kernel(self, datas: list[mujoco.MjData]) -> BatchKernel | None:
        """This morphology's state vectorised over simulations (one ``MjData`` each), or None.

        Called right after the env was reset or set to a state. Native morphologies need none
        (``mujoco.rollout`` does it); Python-stepped ones may offer one (the Hill muscle does).
        """
        return None

    # --- outputs -----------------------------------------------------------------------
    @abc.abstractmethod
    def obs_terms(self) -> list[ObsTerm]:
        """The observation blocks this morphology contributes, in order."""

    @abc.abstractmethod
    def observe(self, model: mujoco.MjModel, data: mujoco.MjData) -> list[np.ndarray]:
        """The observation blocks, matching ``obs_terms`` (may be views into ``data`` or buffers
        the morphology overwrites at the next call: the env copies them at once)."""

    def joint_torque(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Torque the actuators apply on each controlled joint (N m), at the current instant."""
        return data.qfrc_actuator[self._joint_dof].copy()

    def actuator_info(self, model: mujoco.MjModel, data: mujoco.MjData, block: np.ndarray) -> dict[str, np.ndarray]:
        """``info["actuator"]``: at least ``joint_torque``; muscles add activation, length, ...

        Args:
            block: this morphology's part of the observation just built from ``data`` (fresh
                memory), so implementations may return views of it instead of copies.
        """
        return {"joint_torque": self.joint_torque(model, data)}

    @property
    def joints(self) -> tuple[str, ...]:
        return self._joints

    def _set_joints(self, body: BodyModel) -> None:
        if not body.joints:
            raise ValueError(f"{self.name}: the body model names no controllable joints")
        self._joints = tuple(body.joints)


def muscle_info(joint_torque: np.ndarray, block: np.ndarray, n: int) -> dict[str, np.ndarray]:
    """``info["actuator"]`` of a muscle morphology whose observation block is the four muscle
    terms (length, velocity, force, activation; ``n`` muscles each), as views of that block
    (plain slices: the cheapest way to take them)."""
    return {
        "joint_torque": joint_torque,
        "activation": block[3 * n :],
        "length": block[:n],
        "velocity": block[n : 2 * n],
        "force": block[2 * n : 3 * n],
    }


def fast_index(indices) -> slice | np.ndarray:
    """A slice when the indices are contiguous and increasing (cheaper to apply), else an array."""
    arr = np.asarray(indices, dtype=int)
    if arr.size and np.array_equal(arr, np.arange(arr[0], arr[0] + arr.size)):
        return slice(int(arr[0]), int(arr[0]) + arr.size)
    return arr


def check_positive(owner: str, **values: float) -> None:
    """Raise a ValueError naming the first value that is not a positive finite number (or array)."""
    for key, value in values.items():
        if np.any(numbers(owner, key, value) <= 0):
            raise ValueError(f"{owner}: {key} must be positive and finite, got {value!r}")


def per_joint(owner: str, key: str, value, n: int) -> np.ndarray:
    """Broadcast a scalar or per-joint sequence to an array of ``n`` finite floats."""
    return numbers(owner, key, value, n)
