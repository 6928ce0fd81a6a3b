"""Environment layout for training: P worker processes x K sequential envs each.

Each worker holds an :class:`EnvGroup`, a small ``gymnasium.Env`` that owns K environments,
steps them in turn, rescales actions from [-1, 1] to each env's bounds and resets finished
episodes itself. Its "observation" is a transport packet (a ``Dict`` space) carrying, per
env, the observation to act from, the true next observation (the *final* one when an episode
ended), the reward and the termination and truncation flags. The group itself never ends, so
the surrounding Gymnasium vector env never auto-resets and its autoreset convention does not
matter. P groups run in a ``gymnasium.vector.AsyncVectorEnv`` (shared memory) when P > 1 and
in-process when P == 1 (:class:`GroupSyncVectorEnv`, a ``SyncVectorEnv`` without per-step
copies).
"""

from __future__ import annotations

import pickle
from typing import Any, Callable

import gymnasium as gym
import numpy as np
from gymnasium import spaces

EnvSpec = str | Callable[..., gym.Env]


def make_env(env: EnvSpec, env_kwargs: dict[str, Any] | None = None, **extra: Any) -> gym.Env:
    """Builds one environment from a Gymnasium id or a factory.

    Args:
        env: a registered id (``"Pendulum-v1"``, ``"myomorph/..."``) or a callable.
        env_kwargs: keyword arguments for ``gym.make`` or the callable.
        **extra: further keyword arguments (e.g. ``render_mode``).

    Returns:
        The environment, with a flattened Box observation space.
    """
    kwargs = {**(env_kwargs or {}), **extra}
    if isinstance(env, str):
        if env.startswith("myomorph/"):
            try:  # registers the myomorph ids (also inside spawned workers)
                import myomorph.envs  # noqa: F401
            except ImportError:
                pass
        instance = gym.make(env, **kwargs)
    else:
        instance = env(**kwargs)
    if not isinstance(instance.action_space, spaces.Box):
        raise TypeError(f"MPO needs a Box action space, got {instance.action_space}")
    if not np.all(np.isfinite(instance.action_space.low)) or not np.all(np.isfinite(instance.action_space.high)):
        raise ValueError("MPO needs finite action bounds to rescale [-1, 1] actions")
    if not isinstance(instance.observation_space, spaces.Box) or len(instance.observation_space.shape) != 1:
        instance = gym.wrappers.FlattenObservation(instance)
    return instance


class ActionRescaler:
    """Clips actions to [-1, 1] and maps them affinely onto a Box's bounds."""

    def __init__(self, space: spaces.Box) -> None:
        self.low = np.asarray(space.low, np.float64)
        self.high = np.asarray(space.high, np.float64)
        self.dtype = space.dtype

    def __call__(self, action: np.ndarray) -> np.ndarray:
        unit = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
        return (self.low + (unit + 1.0) * 0.5 * (self.high - self.low)).astype(self.dtype)


class EnvGroup(gym.Env):
    """K environments stepped in turn, with internal auto-reset (see module docstring).

    Args:
        env: id or factory of one environment.
        count: K, the number of environments.
        env_kwargs: passed to each environment's constructor.
    """

    def __init__(self, env: EnvSpec, count: int, env_kwargs: dict[str, Any] | None = None):
        self.envs = [make_env(env, env_kwargs) for _ in range(count)]
        first = self.envs[0]
        self.rescale = ActionRescaler(first.action_space)
        self.obs_dim = int(first.observation_space.shape[0])
        self.act_dim = int(first.action_space.shape[0])
        box = lambda *shape: spaces.Box(-np.inf, np.inf, shape, np.float32)  # noqa: E731
        flags = spaces.Box(0, 1, (count,), np.uint8)
        self.observation_space = spaces.Dict(
            dict(
                obs=box(count, self.obs_dim),
                next_obs=box(count, self.obs_dim),
                reward=box(count),
                terminated=flags,
                truncated=flags,
            )
        )
        self.action_space = spaces.Box(-np.inf, np.inf, (count, self.act_dim), np.float32)
        self._obs = np.zeros((count, self.obs_dim), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Resets all K envs; env i gets the i-th seed spawned from ``seed``."""
        super().reset(seed=seed)
        seeds = (
            np.random.SeedSequence(seed).generate_state(len(self.envs)) if seed is not None else [None] * len(self.envs)
        )
        for i, (env, s) in enumerate(zip(self.envs, seeds)):
            obs, _ = env.reset(seed=None if s is None else int(s))
            self._obs[i] = obs
        zeros = np.zeros(len(self.envs), np.uint8)
        packet = dict(
            obs=self._obs.copy(),
            next_obs=self._obs.copy(),
            reward=np.zeros(len(self.envs), np.float32),
            terminated=zeros,
            truncated=zeros.copy(),
        )
        return packet, {}

    def step(self, actions: np.ndarray):
        """Steps every env with its row of ``actions`` (in [-1, 1] units)."""
        count = len(self.envs)
        next_obs = np.empty((count, self.obs_dim), np.float32)
        rewards = np.empty(count, np.float32)
        terminated = np.zeros(count, np.uint8)
        truncated = np.zeros(count, np.uint8)
        scaled = self.rescale(actions)  # one affine map of the whole (K, act_dim) block
        for i, env in enumerate(self.envs):
            obs, reward, term, trunc, _ = env.step(scaled[i])
            next_obs[i], rewards[i] = obs, reward
            terminated[i], truncated[i] = bool(term), bool(trunc)
            if term or trunc:
                obs, _ = env.reset()
            self._obs[i] = obs
        packet = dict(
            obs=self._obs.copy(), next_obs=next_obs, reward=rewards, terminated=terminated, truncated=truncated
        )
        return packet, 0.0, False, False, {}

    def picklable(self) -> bool:
        """Whether the envs' full state survives ``pickle`` (needed for exact resume)."""
        try:
            pickle.loads(pickle.dumps(self.envs))
            return True
        except Exception:  # noqa: BLE001 - any failure means "use reseed mode"
            return False

    def get_state(self) -> bytes:
        """Pickles the K envs (physics, RNGs, time-limit counters) and current obs."""
        return pickle.dumps((self.envs, self._obs))

    @property
    def env_state(self) -> bytes:
        """Same as ``get_state()``; assignable (used through ``VectorEnv.set_attr``)."""
        return self.get_state()

    @env_state.setter
    def env_state(self, state: bytes) -> None:
        old = self.envs
        self.envs, self._obs = pickle.loads(state)
        for env in old:
            env.close()

    def close(self) -> None:
        for env in self.envs:
            env.close()


class GroupSyncVectorEnv(gym.vector.SyncVectorEnv):
    """The in-process vector env over one :class:`EnvGroup`, stepped without per-step copies.

    ``SyncVectorEnv.step`` copies every packet twice (into its batched buffers, then a deep
    copy of those) and checks for auto-resets, which an ``EnvGroup`` never needs: it resets
    its envs itself and its packet arrays are freshly allocated every step. This ``step``
    returns the group's packet arrays with a leading axis of 1, the same values and dtypes
    ``SyncVectorEnv`` returns; ``reset``, ``call``, ``set_attr`` and ``close`` are
    ``SyncVectorEnv``'s.
    """

    def step(self, actions: np.ndarray):
        """Steps the group with ``actions[0]``; returns batched (leading axis 1) results."""
        if len(self.envs) != 1 or not isinstance(self.envs[0], EnvGroup):
            return super().step(actions)
        packet, reward, terminated, truncated, _ = self.envs[0].step(np.asarray(actions)[0])
        batched = {key: value[None] for key, value in packet.items()}
        return batched, np.array([reward]), np.array([terminated]), np.array([truncated]), {}


def make_vector_env(
    env: EnvSpec, parallel: int, sequential: int, env_kwargs: dict[str, Any] | None = None, context: str | None = None
) -> gym.vector.VectorEnv:
    """Builds the P x K training layout (see module docstring).

    Args:
        env: id or factory of one environment.
        parallel: P, worker processes (1 = in-process ``SyncVectorEnv``).
        sequential: K, environments per worker.
        env_kwargs: passed to every environment.
        context: multiprocessing start method for ``AsyncVectorEnv`` (None = default).

    Returns:
        A vector env over P ``EnvGroup``s.
    """
    fns = [lambda: EnvGroup(env, sequential, env_kwargs) for _ in range(parallel)]
    if parallel == 1:
        return GroupSyncVectorEnv(fns)
    return gym.vector.AsyncVectorEnv(fns, shared_memory=True, context=context)


def flatten_packet(packet: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Merges the (P, K, ...) arrays of a vector packet into (P * K, ...)."""
    return {k: np.asarray(v).reshape((-1,) + np.asarray(v).shape[2:]) for k, v in packet.items()}
