"""``MorphologyEnv``: a Gymnasium env composed of a body model, a morphology and a task."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from myomorph.envs.actuator_info import ActuatorInfo
from myomorph.health import HealthMonitor, disable_autoreset
from myomorph.models import BodyModel
from myomorph.models.base import drop_inert_tendons
from myomorph.morphologies import Morphology, make_morphology
from myomorph.morphologies.base import fast_index
from myomorph.tasks import Task
from myomorph.terms import ObsTerm


_make_actuator_info = ActuatorInfo._make


class MorphologyEnv(gym.Env):
    """A body, an actuator morphology and a task, as one Gymnasium environment.

    Observation (paper Table 6), in this order: joint positions and joint velocities of the
    controlled joints; the morphology's terms (muscle: ``muscle_length``, ``muscle_velocity``,
    ``muscle_force``, ``muscle_activation``; torque-like: ``actuator_length``,
    ``actuator_velocity``, ``actuator_force``); the task's terms (reaching: ``goal_position``,
    ``hand_position``). ``env.unwrapped.obs_layout`` lists (name, slice).

    Action: the morphology's control vector, ``[0, 1]`` per muscle or ``[-1, 1]`` per joint
    (torque command, PD target or filter input). Actions outside the bounds are clipped; an
    action of the wrong shape or with NaN/inf raises ValueError.

    Reward: the sum of the task's named terms, each in ``info["reward_terms"]`` (reaching:
    ``distance``, ``effort``, ``constant`` and, where enabled, ``reach_bonus``).

    Info: ``reward_terms``, ``distance`` (hand-goal, m), ``diverged`` (bool), ``actuator``
    (``joint_torque`` per joint in N m and, for muscles, ``activation``, ``length``,
    ``velocity``, ``force`` per muscle in action order, all at the instant of the observation;
    the muscle arrays share memory with the observation vector, so copy before mutating either).
    For the muscles, ``info["actuator"]`` is a read-only :class:`ActuatorInfo` (a dict that
    computes its arrays on first access, same values whenever read); ``dict(...)`` copies it.

    ``reset(options={"goal": (x, y)})`` fixes the goal of a reaching task (evaluation on fixed
    goals); the random stream advances as in any reset.

    If the simulation diverges (a MuJoCo warning or non-finite state), the episode terminates with
    ``info["diverged"] = True``, ``info["divergence"]`` saying why, a finite reward
    ``divergence_penalty`` and the last healthy observation; stepping again needs a reset.

    Args:
        body: a :class:`~myomorph.models.BodyModel`.
        morphology: a registry name or a :class:`~myomorph.morphologies.Morphology`.
        task: a :class:`~myomorph.tasks.Task`.
        morphology_kwargs: passed to the morphology when given by name.
        timestep: physics time step (s); default the model's.
        frame_skip: physics steps per control step; default the body's.
        divergence_penalty: the reward of a step on which the simulation diverged.
        perturbations: model edits such as :class:`~myomorph.perturbations.AddedMass`; those with
            a ``timed_force(model)`` method (:class:`~myomorph.perturbations.HipForce`) also act
            while stepping (their drivers are in ``timed_forces``).
        render_mode: ``"rgb_array"`` or None.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
        body: BodyModel,
        morphology: str | Morphology,
        task: Task,
        morphology_kwargs: dict[str, Any] | None = None,
        timestep: float | None = None,
        frame_skip: int | None = None,
        divergence_penalty: float = -100.0,
        perturbations: tuple | list = (),
        render_mode: str | None = None,
    ) -> None:
        self._init_args = dict(
            body=body,
            morphology=morphology,
            task=task,
            morphology_kwargs=morphology_kwargs,
            timestep=timestep,
            frame_skip=frame_skip,
            divergence_penalty=divergence_penalty,
            perturbations=tuple(perturbations),
            render_mode=render_mode,
        )
        if isinstance(morphology, str):
            morphology = make_morphology(morphology, **(morphology_kwargs or {}))
        elif morphology_kwargs:
            raise ValueError("morphology_kwargs only apply when the morphology is given by name")
        frame_skip = body.frame_skip if frame_skip is None else frame_skip
        if isinstance(frame_skip, bool) or not (isinstance(frame_skip, (int, np.integer)) and frame_skip >= 1):
            raise ValueError(f"frame_skip must be a positive integer, got {frame_skip!r}")
        if not np.isfinite(divergence_penalty):
            raise ValueError("divergence_penalty must be finite")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unsupported render_mode {render_mode!r}; use 'rgb_array' or None")

        self.body, self.morphology, self.task = body, morphology, task
        self.frame_skip = int(frame_skip)
        self.divergence_penalty = float(divergence_penalty)
        self.render_mode = render_mode

        spec = body.spec(timestep)
        morphology.build(spec, body)
        morphology.configure_commands(body)
        task.build(spec, body)
        for perturbation in perturbations:
            perturbation.apply(spec)
        if not morphology.reads_tendons:
            drop_inert_tendons(spec)
        self.model = spec.compile()
        disable_autoreset(self.model)
        self.data = mujoco.MjData(self.model)
        # perturbations that act while stepping (HipForce): driven around every control step
        self.timed_forces = [p.timed_force(self.model) for p in perturbations if hasattr(p, "timed_force")]
        morphology.bind(self.model, self.data)
        task.bind(self.model, body)
        self.dt = self.model.opt.timestep * self.frame_skip
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

        joints = [self.model.joint(j) for j in body.joints]
        # slices give live views; index arrays (joints not contiguous in qpos, e.g. the Biped's
        # knee slides between its hinges) would copy, so those are applied at every observation
        self._joint_index = (fast_index([j.qposadr[0] for j in joints]), fast_index([j.dofadr[0] for j in joints]))
        nj = len(joints)
        terms = [ObsTerm("joint_position", nj), ObsTerm("joint_velocity", nj)]
        terms += morphology.obs_terms() + task.obs_terms()
        self.obs_layout: list[tuple[str, slice]] = []
        start = 0
        for term in terms:
            self.obs_layout.append((term.name, slice(start, start + term.size)))
            start += term.size
        n_morph = sum(t.size for t in morphology.obs_terms())
        self._morph_slice = slice(2 * nj, 2 * nj + n_morph)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(start,), dtype=np.float64)
        low, high = morphology.command_bounds()
        self.action_space = gym.spaces.Box(low, high, dtype=np.float64)
        self._low, self._high = low, high

        self._health = HealthMonitor(self.model)
        # lazy where it pays: the muscles' five arrays (a one-array dict is cheaper built)
        self._lazy_actuator = (
            type(morphology).joint_torque is Morphology.joint_torque
            and type(morphology).actuator_info is not Morphology.actuator_info
        )
        self._qfrc_actuator = self.data.qfrc_actuator  # a live view (MjData's arrays never move)
        self._diverged = False
        self._last_obs = np.zeros(start)
        self._last_distance = float("nan")
        self._renderer = None

    # --- Gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        self.morphology.reset(self.model, self.data)
        self.task.reset(self.model, self.data, self.np_random)
        unknown = sorted(set(options or {}) - {"goal"})
        if unknown:
            raise ValueError(f"reset: unknown option(s) {unknown}; known: ['goal']")
        if options and "goal" in options:
            set_goal = getattr(self.task, "set_goal", None)
            if set_goal is None:
                raise ValueError(f"task {self.task.name!r} has no goal to set")
            set_goal(self.model, self.data, options["goal"])
        self._forward()
        self.task.start(self.model, self.data, self.dt)
        self._health.mark(self.data)
        self._diverged = False
        obs = self._observe()
        return obs, self._info({}, {}, obs)

    def step(self, action):
        if self._diverged:
            raise RuntimeError("the simulation diverged on the last step; call reset() before stepping")
        control = self._check_action(action)
        model, data, morph = self.model, self.data, self.morphology
        control = morph.expand(control)
        morph.apply_action(model, data, control)
        problem = None
        for timed in self.timed_forces:
            timed.before_step(data)
        if morph.python_step:
            for _ in range(self.frame_skip):
                morph.update_forces(model, data)
                mujoco.mj_step(model, data)
                morph.after_physics_step(model, data)
                problem = self._health.check(data)
                if problem:
                    break
        else:
            mujoco.mj_step(model, data, nstep=self.frame_skip)
        for timed in reversed(self.timed_forces):
            timed.after_step(data)
        if problem is None:
            self._forward()  # its checks also see the last physics step's state
            problem = self._health.check_state(data)
        if problem is not None:
            return self._diverge(problem)
        result = self.task.evaluate(model, data, control)
        obs = self._observe()
        return obs, result.reward, result.terminated, False, self._info(result.terms, result.info, obs)

    def actuator_state(self) -> dict[str, np.ndarray]:
        """``info["actuator"]`` for the state ``data`` holds now (after editing it, call
        ``mujoco.mj_forward`` or reset first)."""
        obs = self._observe()
        return self.morphology.actuator_info(self.model, self.data, obs[self._morph_slice])

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, 480, 640)
        # the body's "top" camera (the arms), else its first camera (the Biped's "track"), else free
        camera = self.model.camera("top").id if "top" in self._camera_names() else (0 if self.model.ncam else -1)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def _camera_names(self) -> list[str]:
        return [self.model.camera(i).name for i in range(self.model.ncam)]

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- internals ---------------------------------------------------------------------------
    def _forward(self) -> None:
        """Bring every derived quantity (sites, actuator forces) to the current state."""
        if self.morphology.python_step:
            self.morphology.update_forces(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def _check_action(self, action) -> np.ndarray:
        if np.iscomplexobj(action):
            raise ValueError(f"action must be real, got a complex array: {action}")
        control = np.asarray(action, dtype=np.float64)
        if control.shape != self._low.shape:
            raise ValueError(f"action has shape {control.shape}, but {self.morphology.name} expects {self._low.shape}")
        if not np.isfinite(control).all():
            raise ValueError(f"action contains NaN or inf: {control}")
        return np.minimum(np.maximum(control, self._low), self._high)  # np.clip is slower

    def _observe(self) -> np.ndarray:
        data = self.data
        obs = np.concatenate(
            [
                data.qpos[self._joint_index[0]],
                data.qvel[self._joint_index[1]],
                *self.morphology.observe(self.model, data),
                *self.task.observe(self.model, data),
            ]
        )
        self._last_obs = obs
        return obs

    def _info(self, terms: dict[str, float], task_info: dict[str, Any], obs: np.ndarray) -> dict[str, Any]:
        if self._lazy_actuator:
            actuator = _make_actuator_info(
                (self.morphology, self.model, self._qfrc_actuator.copy(), obs, self._morph_slice)
            )
        else:
            actuator = self.morphology.actuator_info(self.model, self.data, obs[self._morph_slice])
        info = {"reward_terms": terms, **task_info, "diverged": False, "actuator": actuator}
        if "distance" in task_info:
            self._last_distance = task_info["distance"]
        return info

    def _diverge(self, problem: str):
        self._diverged = True
        info = {
            "reward_terms": {"divergence_penalty": self.divergence_penalty},
            "distance": self._last_distance,
            "diverged": True,
            "divergence": problem,
            "actuator": {},
        }
        return self._last_obs.copy(), self.divergence_penalty, True, False, info

    # --- simulation state: MuJoCo's plus what the morphology and task hold in Python ----------
    def get_sim_state(self) -> dict[str, np.ndarray]:
        """The complete simulation state (MuJoCo integration state, morphology, task)."""
        sim = np.empty(mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(self.model, self.data, sim, mujoco.mjtState.mjSTATE_INTEGRATION)
        return {"sim": sim, "morphology": self.morphology.get_state(), "task": self.task.get_state()}

    def set_sim_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`get_sim_state` (also across envs of the same layout, e.g. a perturbed
        plant and its nominal prediction model); the episode continues from there."""
        mujoco.mj_setState(self.model, self.data, state["sim"], mujoco.mjtState.mjSTATE_INTEGRATION)
        self.morphology.set_state(state["morphology"])
        self.task.set_state(state["task"])
        self._forward()
        self._health.mark(self.data)
        self._diverged = False

    # --- pickling: rebuild from the constructor arguments, then restore the state -------------
    def __getstate__(self) -> dict[str, Any]:
        return {
            "init_args": self._init_args,
            **self.get_sim_state(),
            "rng": None if self._np_random is None else self._np_random.bit_generator.state,
            "diverged": self._diverged,
            "last_obs": self._last_obs,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state["init_args"])
        self.set_sim_state(state)
        if state["rng"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["rng"]
        self._diverged = state["diverged"]
        self._last_obs = state["last_obs"]
