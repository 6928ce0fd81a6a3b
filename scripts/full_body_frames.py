"""Frame strips of optimised FullBody movements (squat, jump; muscle and torque) as one PNG.

    MUJOCO_GL=egl python scripts/full_body_frames.py RUN_DIR [RUN_DIR ...] --out docs/img/full_body_frames.png

Each RUN_DIR is a finished ``cmaes`` run (``config.json`` and ``best_controls.npy``, e.g. of the
``fig3_oc_fullbody`` sweep); its best controls are replayed through the env from the run's reset
seed and ``--frames`` evenly spaced frames drawn by the body's tracking camera, one row per run.
Headless machines need ``MUJOCO_GL=egl`` (or ``osmesa``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np

from myomorph.envs import make_env


def replay_frames(run_dir: Path, frames: int, size: tuple[int, int]) -> tuple[str, list[np.ndarray], list[float]]:
    record = json.loads((run_dir / "config.json").read_text())
    cfg = record["config"]
    controls = np.load(run_dir / "best_controls.npy")
    env = make_env(cfg["task"], cfg["morphology"])
    env.reset(seed=max(int(cfg.get("reset_seed", 0)), 0))
    renderer = mujoco.Renderer(env.model, *size)
    camera = env.model.camera("track").id
    keep = set(np.linspace(0, len(controls), frames).round().astype(int).tolist())
    images, times = [], []
    for k in range(len(controls) + 1):
        if k in keep:
            renderer.update_scene(env.data, camera=camera)
            images.append(renderer.render().copy())
            times.append(env.data.time)
        if k < len(controls):
            if env.step(controls[k])[4]["diverged"]:
                break
    renderer.close()
    cost = (
        json.loads((run_dir / "result.json").read_text()).get("best_cost", float("nan"))
        if (run_dir / "result.json").exists()
        else float("nan")
    )
    return (
        f"{cfg['task']} {cfg['morphology']} (c={cfg['c']}, {cfg['generations']} gen., cost {cost:.3g})",
        images,
        times,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--frames", type=int, default=6)
    parser.add_argument("--out", type=Path, default=Path("docs/img/full_body_frames.png"))
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [replay_frames(r, args.frames, (240, 180)) for r in args.runs]
    fig, axes = plt.subplots(len(rows), args.frames, figsize=(1.5 * args.frames, 2.1 * len(rows)), squeeze=False)
    for r, (title, images, times) in enumerate(rows):
        for c in range(args.frames):
            ax = axes[r, c]
            ax.axis("off")
            if c < len(images):
                ax.imshow(images[c])
                ax.set_title(f"{times[c]:.2f} s", fontsize=7)
        axes[r, 0].text(0.0, 1.18, title, transform=axes[r, 0].transAxes, fontsize=8, ha="left")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=80)
    print(f"figure: {args.out} ({args.out.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    main()
