"""``myomorph train`` and ``myomorph play``."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path


def _train(args) -> int:
    import myomorph  # noqa: F401  (registers the envs)
    from myomorph.rl.config import MPOConfig
    from myomorph.rl.trainer import train

    if args.agent != "mpo":
        raise ValueError(f"unknown agent {args.agent!r}; available: mpo")
    if args.steps <= 0:
        raise ValueError(f"--steps must be positive, got {args.steps}")
    config = MPOConfig.from_toml(args.config) if args.config else MPOConfig()
    env_kwargs = json.loads(args.env_kwargs) if args.env_kwargs else {}
    result = train(args.env_id, config, steps=args.steps, seed=args.seed, out_dir=args.out,
                   env_kwargs=env_kwargs, test_episodes=args.test_episodes,
                   epoch_steps=args.epoch_steps, verbose=True)
    print(f"final test return {result['test_return_mean']:.3f} +- {result['test_return_std']:.3f} "
          f"after {result['steps']} steps ({result['wall_time']:.0f} s); run in {args.out}")
    return 0


def _train_dir(run_dir: Path) -> Path:
    """A ``myomorph train`` directory, or a runner's MPO run (its ``mpo/`` folder)."""
    if (run_dir / "checkpoint.pt").exists():
        return run_dir
    if (run_dir / "mpo" / "checkpoint.pt").exists():
        return run_dir / "mpo"
    raise FileNotFoundError(f"{run_dir} holds no trained policy (no checkpoint.pt here or in mpo/)")


def _play(args) -> int:
    import myomorph  # noqa: F401
    from myomorph.rl.play import evaluate, renderer_problem

    run_dir = _train_dir(Path(args.run_dir))
    video_dir = None
    if args.video:
        settings = json.loads((run_dir / "config.json").read_text())
        problem = renderer_problem(settings["env"], settings.get("env_kwargs"))
        if problem:
            print(f"no video: {problem}")
        else:
            video_dir = Path(tempfile.mkdtemp(prefix="myomorph-video-"))
    out = evaluate(run_dir, episodes=args.episodes, seed=args.seed, video_dir=video_dir)
    print(f"score {out['score']:.3f} +- {out['std']:.3f} over {args.episodes} episodes "
          f"(lengths {min(out['lengths'])}..{max(out['lengths'])})")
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
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="the run directory (resumed if it holds a checkpoint)")
    p.add_argument("--epoch-steps", type=int, default=20_000)
    p.add_argument("--test-episodes", type=int, default=5)
    p.add_argument("--env-kwargs", help="JSON of gymnasium.make keyword arguments")
    p.set_defaults(func=_train)

    p = subparsers.add_parser("play", help="replay a trained policy and report its score")
    p.add_argument("run_dir")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--video", help="write one episode as this MP4 file (needs a renderer, e.g. MUJOCO_GL=egl, and imageio-ffmpeg)")
    p.set_defaults(func=_play)
