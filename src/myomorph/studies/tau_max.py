"""Match the torque arm's tau_max to the torques the muscle arm uses (paper Suppl. B.1).

"The maximum torques for the torque actuators were matched to the highest achieved torques by
the trained muscle policies": optimise each ArmHill task with the Hill-muscle arm (CMA-ES), replay
the best solution through the env and record the largest joint torque the muscles produced, per
joint. ``python -m myomorph.studies.tau_max`` prints the table that ``TAU_MAX`` in
``myomorph.envs.domains.arm_hill`` is set from.
"""

from __future__ import annotations

import argparse

import numpy as np

from myomorph.envs import make_env
from myomorph.optim import cmaes
from myomorph.optim.config import OCConfig
from myomorph.optim.problem import ControlProblem, episode_duration
from myomorph.progress import generation_progress


def peak_torques(
    task: str,
    generations: int = 40,
    seeds: tuple[int, ...] = (1, 2, 3),
    c: float = OCConfig.c,
    workers: int | None = None,
) -> np.ndarray:
    """(seeds, joints) largest |joint torque| of the muscle arm's best solution per seed."""
    peaks = []
    for seed in seeds:
        problem = ControlProblem(
            {"task": task, "morphology": "muscle"},
            duration=episode_duration({"task": task, "morphology": "torque"}),
            c=c,
            workers=workers,
        )
        progress = generation_progress(f"{task} seed {seed}", generations)
        state = cmaes.optimize(problem, generations=generations, seed=seed, callback=progress)
        controls = problem.param.controls(state.best_x)[0]
        problem.close()
        peaks.append(replay_peak(task, controls))
    return np.array(peaks)


def replay_peak(task: str, controls: np.ndarray, morphology: str = "muscle") -> np.ndarray:
    """The largest |joint torque| per controlled joint while the env replays ``controls`` from its
    reset state (seed 0), up to a divergence."""
    env = make_env(task, morphology)
    env.reset(seed=0)
    peak = np.zeros(len(env.body.joints))
    for u in controls:
        info = env.step(u)[4]
        if info["diverged"]:
            break
        peak = np.maximum(peak, np.abs(info["actuator"]["joint_torque"]))
    return peak


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--generations", type=int, default=40)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    args = parser.parse_args()
    print("task                  seed  peak shoulder [N m]  peak elbow [N m]")
    overall = []
    for task in ("ArmHillSmoothReach", "ArmHillBallHit"):
        peaks = peak_torques(task, args.generations, tuple(args.seeds))
        overall.append(peaks.max(axis=0))
        for seed, p in zip(args.seeds, peaks):
            print(f"{task:20s} {seed:5d} {p[0]:20.2f} {p[1]:17.2f}")
    top = np.max(overall, axis=0)
    print(f"largest over tasks and seeds: shoulder {top[0]:.2f}, elbow {top[1]:.2f} N m")


if __name__ == "__main__":
    main()
