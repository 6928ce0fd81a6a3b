"""A frame strip of trained hopping policies (one row per run) for the README.

    MUJOCO_GL=egl python scripts/frame_strip.py RUN_DIR... --out docs/img/hop_strip.png [--frames 8 --every 10]

Each row: the deterministic policy of a run from seed 0, every ``--every`` control steps, rendered
by the env's own camera (the Biped's tracking camera), scaled down and labelled by the run's env.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import myomorph  # noqa: F401
from myomorph.rl import load_policy
from myomorph.rl.envs import make_env
from myomorph.studies.hopping import policy_dir


def frames(run: str, n: int, every: int, seed: int = 0) -> tuple[list[np.ndarray], str]:
    policy = load_policy(policy_dir(run))
    env = make_env(policy.settings["env"], policy.settings.get("env_kwargs"), render_mode="rgb_array")
    obs, _ = env.reset(seed=seed)
    out, k, done = [env.render()[::2, ::2]], 0, False
    while len(out) < n and not done:
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        k += 1
        done = terminated or truncated
        if k % every == 0 or done:
            out.append(env.render()[::2, ::2])
    env.close()
    while len(out) < n:
        out.append(np.zeros_like(out[0]))
    return out, policy.settings["env"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--out", required=True)
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--every", type=int, default=10, help="control steps (0.01 s) between frames")
    args = parser.parse_args()
    from myomorph.report.figure import new_figure

    rows = [frames(r, args.frames, args.every) for r in args.runs]
    fig = new_figure(figsize=(1.6 * args.frames, 1.4 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), 1, squeeze=False)[:, 0]
    for ax, (imgs, env_id) in zip(axes, rows):
        ax.imshow(np.concatenate(imgs, axis=1))
        ax.set_axis_off()
        ax.set_title(f"{env_id}: every {args.every * 0.01:.2f} s", fontsize=8)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100)
    print(args.out)


if __name__ == "__main__":
    main()
