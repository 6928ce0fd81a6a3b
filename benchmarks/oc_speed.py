"""Speed of open-loop optimal control: one full CMA-ES run on the Hill arm and on the torque arm.

    python benchmarks/oc_speed.py [--generations 100] [--workers 2]

For each morphology on ArmHill smooth point-reaching (0.9 s, c = 0.3 s, population 36): the wall
time of the CMA-ES run with the batched simulator myomorph picks (``mujoco.rollout`` over threads
for the torque arm, the Hill muscle's vectorised batch over threads for the muscle arm), its
rollouts/s and physics steps/s, and the rollouts/s of the naive sequential loop (``env.step``,
one rollout after another) measured on one generation in the same run, with the speed-up.
Target (issue 4): the Hill arm's full run under 30 s on a 2-core machine.
"""

from __future__ import annotations

import argparse
import platform
import time

import mujoco
import numpy as np

from myomorph.envs import make_env
from myomorph.optim import cmaes
from myomorph.optim.problem import ControlProblem
from myomorph.envs.batch import EnvLoop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--popsize", type=int, default=36)
    parser.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    args = parser.parse_args()
    print(
        f"oc_speed: ArmHillSmoothReach, {args.popsize} x {args.generations}, 0.9 s, c = 0.3 s; "
        f"mujoco {mujoco.__version__}, {platform.machine()}"
    )
    print(
        f"{'morphology':10s} {'wall [s]':>9s} {'rollouts/s':>11s} {'physics steps/s':>16s} "
        f"{'naive rollouts/s':>17s} {'speed-up':>9s} {'best cost':>10s}"
    )
    for morph in ("muscle", "torque"):
        args_env = {"task": "ArmHillSmoothReach", "morphology": morph}
        problem = ControlProblem(args_env, duration=0.9, c=0.3, workers=args.workers)
        steps_per_rollout = problem.param.steps * problem.env.frame_skip
        start = time.perf_counter()
        state = cmaes.optimize(problem, generations=args.generations, popsize=args.popsize, seed=1)
        wall = time.perf_counter() - start
        rate = state.evaluations / wall
        naive = EnvLoop(make_env(**args_env), seed=0)
        x = np.random.default_rng(0).uniform(0, 1, size=(args.popsize, problem.dim))
        start = time.perf_counter()
        naive.simulate(problem.param.controls(x))
        naive_rate = args.popsize / (time.perf_counter() - start)
        problem.close()
        print(
            f"{morph:10s} {wall:9.1f} {rate:11.1f} {rate * steps_per_rollout:16.0f} "
            f"{naive_rate:17.1f} {rate / naive_rate:9.2f} {state.best_cost:10.2f}"
        )


if __name__ == "__main__":
    main()
