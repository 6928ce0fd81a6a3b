"""Training throughput of myomorph's MPO against Stable-Baselines3 SAC, in one run.

Both learners train on the same env (one environment), with the same batch size and the
same update ratio (gradient steps per env step), the same 256-256 networks and the same
torch thread count. Throughput is env steps per second *with updates*, measured after a
warm-up of ``--warmup`` steps (the learning start of both learners), over ``--steps``
further steps; the learners are run in turn, ``--repeats`` times, and the median is reported
(the machine may be shared).

SAC runs with two schedules of the same ratio: SB3's default (``train_freq=1``,
``gradient_steps=1``: one gradient step after every env step, with SB3's per-call
overhead) and MPO's schedule (``train_freq=50``, ``gradient_steps=50``).

Usage:
    PYTHONPATH=src python benchmarks/rl_speed.py [--env Pendulum-v1] [--steps 2000]

Exits with status 2 if stable-baselines3 is not installed.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
import time


def _parse() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="Pendulum-v1",
                        help="Gymnasium id, e.g. Pendulum-v1 or a myomorph arm env id")
    parser.add_argument("--steps", type=int, default=2000, help="timed env steps per run")
    parser.add_argument("--warmup", type=int, default=1000, help="steps before learning")
    parser.add_argument("--batch-size", type=int, default=100)
    parser.add_argument("--every", type=int, default=50,
                        help="MPO: env steps between update blocks (= gradient steps per "
                             "block, so the update ratio is 1)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="torch threads for both")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def mpo_rate(args: argparse.Namespace) -> float:
    """Env steps/s of myomorph's trainer in its second epoch (all steps with updates)."""
    from myomorph.rl import MPOConfig, train
    from myomorph.rl.logger import read_log

    config = MPOConfig(parallel=1, sequential=1, batch_size=args.batch_size,
                       steps_before_batches=args.warmup, steps_between_batches=args.every,
                       batch_iterations=args.every, buffer_size=100_000)
    with tempfile.TemporaryDirectory() as out:
        # Epoch 1 ends at the warm-up (where the first update block runs); epoch 2 is timed.
        train(args.env, config, steps=args.warmup + args.steps, seed=args.seed, out_dir=out,
              test_episodes=0, epoch_steps=args.warmup, verbose=False, checkpoint_every=10**9)
        rows = read_log(f"{out}/metrics.csv")
    first, second = rows[0], rows[-1]
    steps = int(second["step"]) - int(first["step"])
    return steps / (float(second["time"]) - float(first["time"]))


def sac_rate(args: argparse.Namespace, train_freq: int, gradient_steps: int) -> float:
    """Env steps/s of SB3 SAC after its learning start."""
    import gymnasium as gym
    from stable_baselines3 import SAC

    if args.env.startswith("myomorph/"):
        import myomorph.envs  # noqa: F401  (registers the myomorph ids)
    env = gym.make(args.env)
    model = SAC("MlpPolicy", env, batch_size=args.batch_size, learning_starts=args.warmup,
                train_freq=train_freq, gradient_steps=gradient_steps, buffer_size=100_000,
                seed=args.seed, device="cpu", verbose=0)
    model.learn(args.warmup)
    start = time.perf_counter()
    model.learn(args.steps, reset_num_timesteps=False)
    rate = args.steps / (time.perf_counter() - start)
    env.close()
    return rate


def main() -> int:
    args = _parse()
    try:
        import stable_baselines3
    except ImportError:
        print("stable-baselines3 is not installed (pip install 'myomorph[bench]'); "
              "cannot compare against SAC.", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(args.threads)
    print(f"env {args.env} | batch {args.batch_size} | update ratio 1 gradient step per env "
          f"step | {args.steps} timed steps after {args.warmup} | torch {torch.__version__} "
          f"| SB3 {stable_baselines3.__version__} | threads {args.threads} "
          f"| {platform.processor() or platform.machine()}")
    arms = {"MPO (myomorph, 50 steps / 50 batches)": lambda: mpo_rate(args),
            "SAC (SB3 default schedule, train_freq=1, gradient_steps=1)":
                lambda: sac_rate(args, 1, 1),
            f"SAC (MPO's schedule, train_freq={args.every}, gradient_steps={args.every})":
                lambda: sac_rate(args, args.every, args.every)}
    rates: dict[str, list[float]] = {name: [] for name in arms}
    for repeat in range(args.repeats):
        for name, run in arms.items():
            rates[name].append(run())
            print(f"  repeat {repeat + 1}: {name}: {rates[name][-1]:.1f} steps/s", flush=True)
    medians = {name: statistics.median(values) for name, values in rates.items()}
    print("\nmedian env steps/s (updates included):")
    for name, value in medians.items():
        print(f"  {value:8.1f}  {name}")
    mpo, *sacs = list(medians)
    for sac in sacs:
        print(f"ratio MPO / {sac.split(' (')[0]} [{sac.split('(')[1].rstrip(')')}]: "
              f"{medians[mpo] / medians[sac]:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
