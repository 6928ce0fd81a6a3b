"""``myomorph train`` and ``myomorph play``."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from statistics import fmean


def _user_error(flag: str, exc: Exception) -> ValueError:
    message = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
    return ValueError(f"{flag}: {message}")


def _check_env(env_id: str, env_kwargs: dict) -> None:
    """An unknown id or bad kwargs is a one-line error before anything is written."""
    import difflib

    import gymnasium as gym

    from myomorph.rl.envs import make_env

    if env_id not in gym.registry:
        close = difflib.get_close_matches(env_id, list(gym.registry), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"unknown env id {env_id!r}{hint} (`myomorph envs` lists the myomorph envs)")
    try:
        make_env(env_id, env_kwargs).close()
    except Exception as exc:  # noqa: BLE001 - whatever the env rejects, say so in one line
        raise ValueError(
            f"--env-kwargs {json.dumps(env_kwargs)}: cannot make {env_id} ({type(exc).__name__}: {exc})"
        ) from exc


def _check_out(out: str) -> Path:
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ValueError(f"--out {out}: is a file, not a directory")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"--out {out}: {parent} is a file, not a directory")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"--out {out}: cannot write in {parent}")
    return path


def _train(args) -> int:
    import myomorph  # noqa: F401  (registers the envs)
    from myomorph.rl.config import MPOConfig, TrainSchedule
    from myomorph.rl.trainer import train
    from myomorph.rundir import RunLocked
    from myomorph.rundir.run import UNRECORDED

    if args.agent != "mpo":
        raise ValueError(f"--agent: unknown agent {args.agent!r}; available: mpo")
    given = dict(steps=args.steps, epoch_steps=args.epoch_steps, test_episodes=args.test_episodes)
    try:
        schedule = TrainSchedule.from_dict({k: v for k, v in given.items() if v is not None})
    except (KeyError, TypeError, ValueError) as exc:
        raise _user_error("--steps/--epoch-steps/--test-episodes", exc) from exc
    try:
        config = MPOConfig.from_toml(args.config) if args.config else MPOConfig()
    except OSError as exc:
        raise _user_error(f"--config {args.config}", exc) from exc
    except (KeyError, TypeError, ValueError) as exc:
        raise _user_error(f"--config {args.config}", exc) from exc
    try:
        env_kwargs = json.loads(args.env_kwargs) if args.env_kwargs else {}
    except ValueError as exc:
        raise _user_error("--env-kwargs", ValueError(f"not JSON ({exc})")) from exc
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"--env-kwargs: need a JSON object, got {args.env_kwargs}")
    _check_env(args.env_id, env_kwargs)
    out = _check_out(args.out)
    try:
        result = train(
            args.env_id, config, seed=args.seed, out_dir=out, env_kwargs=env_kwargs, verbose=True, **schedule.to_dict()
        )
    except RunLocked as exc:
        raise ValueError(str(exc)) from exc
    except OSError as exc:
        if getattr(exc, UNRECORDED, None):  # the directory could not be made or locked
            raise _user_error(f"--out {args.out}", exc) from exc
        raise
    mean, std = result["test_return_mean"], result["test_return_std"]
    score = f"{mean:.3f} +- {std:.3f}" if mean is not None else "- (no test episodes)"
    print(f"final test return {score} after {result['steps']} steps ({result['wall_time']:.0f} s); run in {args.out}")
    return 0


def _train_dir(run_dir: Path) -> Path:
    """A run directory of ``myomorph train`` or of the runner's ``mpo`` learner."""
    from myomorph.rl.policy_file import POLICY

    if (run_dir / POLICY).is_file():
        return run_dir
    raise FileNotFoundError(f"{run_dir} holds no trained policy (no {POLICY})")


def _play(args) -> int:
    import myomorph  # noqa: F401
    from myomorph.rl.play import evaluate, load_policy, renderer_problem

    run_dir = _train_dir(Path(args.run_dir))
    video_dir = None
    if args.video:
        settings = load_policy(run_dir, args.policy).settings
        problem = renderer_problem(settings["env"], settings.get("env_kwargs"))
        if problem:
            print(f"no video: {problem}")
        else:
            video_dir = Path(tempfile.mkdtemp(prefix="myomorph-video-"))
    out = evaluate(run_dir, episodes=args.episodes, seed=args.seed, video_dir=video_dir, which=args.policy)
    print(
        f"score {out['score']:.3f} +- {out['std']:.3f} over {args.episodes} episodes "
        f"(lengths {min(out['lengths'])}..{max(out['lengths'])}); "
        f"{100 * out['at_bound']:.1f} % of the action components at a bound"
    )
    if out["final_distances"]:
        print(f"final hand-goal distance {100 * fmean(out['final_distances']):.2f} cm (mean)")
    if video_dir is not None:
        clips = sorted(video_dir.glob("*.mp4"))
        if clips:
            Path(args.video).parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(clips[0]), args.video)
            print(f"video: {args.video}")
        shutil.rmtree(video_dir, ignore_errors=True)
    return 0


def add_cli(subparsers) -> None:
    """Add ``train`` and ``play`` to the main CLI."""
    p = subparsers.add_parser("train", help="train an RL agent (MPO) on any Gymnasium env with a Box action space")
    p.add_argument("env_id")
    p.add_argument("--agent", default="mpo")
    p.add_argument("--config", help="TOML file of MPOConfig overrides (paper Table 4 defaults otherwise)")
    p.add_argument("--steps", type=int, help="total env steps (default: TrainSchedule.steps)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="the run directory (resumed if it holds a checkpoint)")
    p.add_argument("--epoch-steps", type=int, help="default: TrainSchedule.epoch_steps")
    p.add_argument("--test-episodes", type=int, help="default: TrainSchedule.test_episodes")
    p.add_argument("--env-kwargs", help="JSON of gymnasium.make keyword arguments")
    p.set_defaults(func=_train)

    p = subparsers.add_parser("play", help="replay a trained policy and report its score")
    p.add_argument("run_dir")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--video", help="write one episode as this MP4 file (needs a renderer, e.g. MUJOCO_GL=egl, and imageio-ffmpeg)"
    )
    p.add_argument(
        "--policy",
        choices=("last", "best"),
        default="last",
        help="the latest policy (policy.pt, default) or the best epoch's (policy_best.pt: highest mean test return)",
    )
    p.set_defaults(func=_play)
