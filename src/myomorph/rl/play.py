"""Loading trained policies from run directories, evaluation, and optional video."""

from __future__ import annotations

import ctypes.util
import json
import os
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from myomorph.rl.agent import MPOAgent
from myomorph.rl.config import MPOConfig
from myomorph.rl.envs import ActionRescaler, EnvSpec, make_env
from myomorph.rl.policy_file import BEST_POLICY, POLICY, read_policy_file
from myomorph.rl.trainer import int_seeds, run_test_episodes
from myomorph.rundir import store

EVALUATION_STREAM = 3


class Policy:
    """A trained deterministic policy (the Gaussian's mean), in env units.

    Attributes:
        agent: the restored ``MPOAgent`` (without its replay).
        settings: the run's settings (env id, env kwargs, seed, agent config).
        trained: what the policy file says of when it was taken (a best policy's epoch, step
            and test return), or None.
    """

    def __init__(
        self,
        agent: MPOAgent,
        settings: dict[str, Any],
        action_low: np.ndarray,
        action_high: np.ndarray,
        trained: dict | None = None,
    ) -> None:
        self.agent = agent
        self.settings = settings
        self.trained = trained
        self._rescale = ActionRescaler(gym.spaces.Box(action_low, action_high, dtype=np.float64))

    def unit_action(self, obs: np.ndarray) -> np.ndarray:
        """Action in [-1, 1] units for one observation."""
        return self.agent.test_act(np.asarray(obs, np.float32)[None])[0]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Action in the env's units for one observation."""
        return self._rescale(self.unit_action(obs))


#: ``which`` policy of a run -> its file: the latest, or the best epoch's (highest mean test return).
POLICY_FILES = {"last": POLICY, "best": BEST_POLICY}


def policy_path(run_dir: str | Path, which: str = "last") -> Path:
    """The file of a run's ``which`` policy (:data:`POLICY_FILES`); ValueError for another name."""
    if which not in POLICY_FILES:
        raise ValueError(f"policy: which must be one of {', '.join(POLICY_FILES)}, got {which!r}")
    return Path(run_dir) / POLICY_FILES[which]


def load_policy(run_dir: str | Path, which: str = "last") -> Policy:
    """Restores a run's policy from its weights-only policy file: the latest (``policy.pt``)
    or, with ``which="best"``, the best epoch's (``policy_best.pt``).

    Only that file is read (with ``torch.load(weights_only=True)``), never the pickled
    checkpoint, so a run directory from someone else runs no code here.

    Args:
        run_dir: a run directory of ``train``, ``myomorph train`` or the runner's ``mpo``.
        which: ``"last"`` or ``"best"`` (:data:`POLICY_FILES`).

    Returns:
        The deterministic policy (``Policy.trained``: the best file's epoch, step and test
        return; None for the latest).

    Raises:
        PolicyFileError: no such policy file (a run trained before the trainer kept the best
            policy has no ``policy_best.pt``), or one that is refused (not weights-only).
    """
    header, model, normalizer = read_policy_file(policy_path(run_dir, which))
    settings = header["settings"]
    config = MPOConfig.from_dict(dict(settings["agent"], device="cpu", buffer_size=1, parallel=1, sequential=1))
    agent = MPOAgent(header["obs_dim"], header["act_dim"], config, num_envs=1)
    agent.model.load_state_dict(model)
    agent.obs_normalizer.load_state_dict(normalizer)
    return Policy(
        agent,
        settings,
        np.asarray(header["action_low"], np.float64),
        np.asarray(header["action_high"], np.float64),
        header.get("trained"),
    )


#: |unit action| at or above this counts as "at a bound" (the tanh mean head never reaches 1).
AT_BOUND = 0.99


class _BoundTally:
    """An agent's ``test_act`` that also counts the action components at a bound (:data:`AT_BOUND`)."""

    def __init__(self, agent: MPOAgent) -> None:
        self.agent = agent
        self.components = 0
        self.at_bound = 0

    def test_act(self, obs: np.ndarray) -> np.ndarray:
        action = self.agent.test_act(obs)
        self.components += action.size
        self.at_bound += int(np.count_nonzero(np.abs(action) >= AT_BOUND))
        return action


def evaluate(
    run_dir: str | Path,
    episodes: int = 10,
    seed: int = 0,
    env: EnvSpec | None = None,
    env_kwargs: dict[str, Any] | None = None,
    video_dir: str | Path | None = None,
    which: str = "last",
) -> dict[str, Any]:
    """Scores the trained policy of a run on fresh, seeded episodes.

    Args:
        run_dir: a directory written by ``train``.
        episodes: number of episodes.
        seed: root seed of the evaluation episodes (independent of training).
        env: env id or factory; defaults to the run's env id.
        env_kwargs: defaults to the run's env kwargs.
        video_dir: if given, also records one episode with ``RecordVideo`` when a renderer
            (and imageio-ffmpeg) works; otherwise a warning says why not.
        which: the latest policy (``"last"``) or the best epoch's (``"best"``).

    Returns:
        ``score`` (mean return), ``std``, ``returns``, ``lengths``, ``final_distances`` (the
        hand-goal distance, m, at each episode's end, for tasks that report one; else empty),
        ``at_bound`` (the fraction of the greedy actions' components at a bound of [-1, 1],
        |u| >= :data:`AT_BOUND`. Near 1 on a task that rewards precision, the policy sits at a
        corner of its action box and plays one saturated command whatever the goal; on a task
        that rewards speed, bang-bang control is at a bound too) and ``video`` (path or
        None).
    """
    policy = load_policy(run_dir, which)
    if env is None:
        env = policy.settings["env"]
        if not _is_registered(env):
            raise ValueError(f"the run's env {env!r} is not a Gymnasium id; pass env=")
    if env_kwargs is None:
        env_kwargs = policy.settings["env_kwargs"]
    instance = make_env(env, env_kwargs)
    try:
        seeds = int_seeds(seed, episodes, EVALUATION_STREAM)
        tally = _BoundTally(policy.agent)
        returns, lengths, distances = run_test_episodes(tally, instance, seeds)
    finally:
        instance.close()
    video = record_video(policy, env, env_kwargs, video_dir, seed) if video_dir else None
    return dict(
        score=float(np.mean(returns)),
        std=float(np.std(returns)),
        returns=returns,
        lengths=lengths,
        final_distances=distances,
        at_bound=tally.at_bound / tally.components,
        video=video,
    )


def _is_registered(env_id: str) -> bool:
    if env_id.startswith("myomorph/"):
        try:
            import myomorph.envs  # noqa: F401
        except ImportError:
            pass
    return env_id in gym.registry


def renderer_problem(env: EnvSpec, env_kwargs: dict[str, Any] | None = None) -> str | None:
    """Returns why ``rgb_array`` rendering of ``env`` fails here, or None if it works."""
    try:
        import imageio.v2  # noqa: F401
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return (
            "video recording needs imageio and imageio-ffmpeg (pip install 'myomorph[video]'); they are not installed"
        )
    try:
        instance = make_env(env, env_kwargs, render_mode="rgb_array")
        try:
            instance.reset(seed=0)
            frame = instance.render()
        finally:
            instance.close()
    except Exception as error:  # noqa: BLE001 - report any renderer failure
        gl = os.environ.get("MUJOCO_GL", "<unset>")
        libs = {name: ctypes.util.find_library(name) is not None for name in ("EGL", "OSMesa")}
        return (
            f"rendering failed ({type(error).__name__}: {error}); MUJOCO_GL={gl}; "
            f"libEGL found: {libs['EGL']}, libOSMesa found: {libs['OSMesa']}. For MuJoCo "
            "envs try MUJOCO_GL=egl (GPU or Mesa EGL) or MUJOCO_GL=osmesa."
        )
    if frame is None:
        return "the env returned no frame for render_mode='rgb_array'"
    return None


def record_video(
    policy: Policy, env: EnvSpec, env_kwargs: dict[str, Any] | None, video_dir: str | Path, seed: int = 0
) -> str | None:
    """Records one deterministic episode as ``video_dir/episode.mp4`` (imageio with ffmpeg, at the
    env's control rate, from the env's own camera: the Biped's tracking camera); returns the
    folder, or None with a warning."""
    problem = renderer_problem(env, env_kwargs)
    if problem is not None:
        warnings.warn(f"no video: {problem}", stacklevel=2)
        return None
    import imageio.v2 as imageio

    instance = make_env(env, env_kwargs, render_mode="rgb_array")
    Path(video_dir).mkdir(parents=True, exist_ok=True)
    fps = int(instance.metadata.get("render_fps", 30))
    try:
        with imageio.get_writer(Path(video_dir) / "episode.mp4", fps=fps, macro_block_size=8) as writer:
            obs, _ = instance.reset(seed=int_seeds(seed, 1, 4)[0])
            writer.append_data(instance.render())
            done = False
            while not done:
                obs, _, terminated, truncated, _ = instance.step(policy(obs))
                writer.append_data(instance.render())
                done = terminated or truncated
    finally:
        instance.close()
    return str(video_dir)


def read_result(run_dir: str | Path) -> dict[str, Any] | None:
    """The ``result.json`` of a finished run, or None."""
    path = Path(run_dir) / store.RESULT
    return json.loads(path.read_text()) if path.exists() else None
