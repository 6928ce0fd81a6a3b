"""Match the FullBody torque morphology's tau_max to the torques its muscles use (paper Suppl. B.1).

As :mod:`myomorph.studies.tau_max` does for ArmHill: optimise the squat and the jump with the
Hill-muscle FullBody (CMA-ES), replay each best solution through the env and record the largest
|joint torque| the muscles produced, per controlled joint (both legs; the left mirrors the
right). ``python -m myomorph.studies.full_body_tau_max --generations 5 --seeds 1`` prints the
table that ``TAU_MAX`` in ``myomorph.envs.domains.full_body`` is set from.
"""

from __future__ import annotations

import argparse

import numpy as np

from myomorph.envs import make_env
from myomorph.optim import cmaes
from myomorph.optim.problem import ControlProblem
from myomorph.progress import generation_progress
from myomorph.studies.tau_max import replay_peak

TASKS = ("FullBodySquat", "FullBodyJump")


def peak_torques(
    task: str,
    generations: int = 5,
    seeds: tuple[int, ...] = (1,),
    c: float = 0.15,
    popsize: int = 36,
    workers: int | None = None,
) -> tuple[np.ndarray, list[float]]:
    """(seeds, joints) largest |joint torque| of the muscle body's best solution per seed, and the
    best costs."""
    peaks, costs = [], []
    for seed in seeds:
        problem = ControlProblem({"task": task, "morphology": "muscle"}, c=c, workers=workers)
        try:
            progress = generation_progress(f"{task} seed {seed}", generations)
            state = cmaes.optimize(problem, generations=generations, popsize=popsize, seed=seed, callback=progress)
            controls = problem.param.controls(state.best_x)[0]
        finally:
            problem.close()
        peaks.append(replay_peak(task, controls))
        costs.append(float(state.best_cost))
    return np.array(peaks), costs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--generations", type=int, default=5)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--c", type=float, default=0.15)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    joints = make_env(TASKS[0], "muscle").body.joints
    print(f"{'task':14s} seed   cost  " + " ".join(f"{j:>9s}" for j in joints) + "   [N m]")
    overall = []
    for task in TASKS:
        peaks, costs = peak_torques(task, args.generations, tuple(args.seeds), args.c, workers=args.workers)
        overall.append(peaks.max(axis=0))
        for seed, cost, p in zip(args.seeds, costs, peaks):
            print(f"{task:14s} {seed:4d} {cost:7.2f} " + " ".join(f"{x:9.1f}" for x in p))
    top = np.max(overall, axis=0)
    print("largest over tasks and seeds: " + ", ".join(f"{j} {x:.1f}" for j, x in zip(joints, top)))


if __name__ == "__main__":
    main()
