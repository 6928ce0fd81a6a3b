"""The ``myomorph`` command line.

myomorph envs                                   the registered envs as a table
myomorph rollout ENV_ID --policy random|zero    roll a policy out, print returns and a summary
myomorph step-response --out DIR                each morphology's step response (PNG + table)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm


def _cmd_envs(args: argparse.Namespace) -> int:
    import gymnasium as gym

    from myomorph.envs import TASKS, env_id

    rows = []
    for task, entry in TASKS.items():
        for morph in entry.morphologies:
            env = gym.make(env_id(task, morph))
            u = env.unwrapped
            rows.append(
                (
                    env_id(task, morph),
                    str(u.observation_space.shape[0]),
                    f"{u.action_space.shape[0]} in [{u.action_space.low[0]:g}, {u.action_space.high[0]:g}]",
                    f"{u.dt:g}",
                    str(entry.max_episode_steps),
                )
            )
            env.close()
    header = ("id", "obs", "action", "dt [s]", "max steps")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    for row in [header, tuple("-" * w for w in widths), *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)))
    return 0


def _cmd_rollout(args: argparse.Namespace) -> int:
    import myomorph

    if args.steps <= 0:
        raise ValueError(f"--steps must be positive, got {args.steps}")
    env = myomorph.make(args.env_id)
    env.action_space.seed(args.seed)
    obs, info = env.reset(seed=args.seed)
    zero = np.clip(np.zeros(env.action_space.shape), env.action_space.low, env.action_space.high)
    returns, ep_return, ep_len, diverged = [], 0.0, 0, 0
    start = time.perf_counter()
    for _ in tqdm(range(args.steps), desc=args.env_id, unit="step", disable=args.quiet, mininterval=0.5):
        action = env.action_space.sample() if args.policy == "random" else zero
        obs, reward, terminated, truncated, info = env.step(action)
        ep_return += reward
        ep_len += 1
        if terminated or truncated:
            returns.append((ep_return, ep_len, bool(info.get("diverged"))))
            diverged += bool(info.get("diverged"))
            ep_return, ep_len = 0.0, 0
            obs, info = env.reset()
    elapsed = time.perf_counter() - start
    for i, (ret, length, div) in enumerate(returns):
        print(f"episode {i}: return {ret:.3f} over {length} steps" + (" (diverged)" if div else ""))
    if ep_len:
        print(f"unfinished episode: return {ep_return:.3f} over {ep_len} steps")
    rets = np.array([r[0] for r in returns]) if returns else np.array([ep_return])
    print(
        f"summary: env {args.env_id}, policy {args.policy}, seed {args.seed}, {args.steps} steps, "
        f"{len(returns)} finished episodes, mean return {rets.mean():.3f} +- {rets.std():.3f}, "
        f"diverged {diverged}, {args.steps / elapsed:.0f} steps/s"
    )
    return 0


def _cmd_step_response(args: argparse.Namespace) -> int:
    from myomorph.report.step_response import plot
    from myomorph.studies import step_response

    bar = tqdm(total=len(step_response.MORPHOLOGIES), desc="step response", unit="morphology")

    def progress(done, total, name):
        bar.set_postfix_str(name)
        bar.update(1)

    data, md, _ = step_response.run(Path(args.out), duration=args.duration, progress=progress)
    bar.close()
    png = plot(data)
    print(md.read_text())
    print(f"figure: {png}\ntable:  {md}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="myomorph", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("envs", help="list the registered environments")
    p.set_defaults(func=_cmd_envs)

    p = sub.add_parser("rollout", help="roll out a random or zero policy")
    p.add_argument("env_id")
    p.add_argument("--policy", choices=["random", "zero"], default="random")
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_rollout)

    p = sub.add_parser("step-response", help="each morphology's response to a step command")
    p.add_argument("--out", default="results/step_response")
    p.add_argument("--duration", type=float, default=2.0)
    p.set_defaults(func=_cmd_step_response)

    _add_optional_commands(sub)
    return parser


def _add_optional_commands(sub) -> None:
    """Commands of subpackages (experiments, RL) register themselves here."""
    for module in ("myomorph.experiments.cli", "myomorph.experiments.hpo", "myomorph.report.cli", "myomorph.rl.cli"):
        try:
            mod = __import__(module, fromlist=["add_cli"])
        except ModuleNotFoundError as err:
            if err.name and module.startswith(err.name):
                continue  # that subpackage is not part of this installation
            raise
        mod.add_cli(sub)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``myomorph`` command."""
    from myomorph.experiments.queues import honour_interrupts

    honour_interrupts()  # ``myomorph reproduce ... &`` stops on ``kill -INT`` too
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as err:
        print(f"myomorph: error: {' '.join(str(err).split())}", file=sys.stderr)  # one line
        return 2


if __name__ == "__main__":
    sys.exit(main())
