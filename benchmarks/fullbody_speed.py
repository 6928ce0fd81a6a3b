"""Speed of FullBody optimal control: one CMA-ES generation (36 squats) and a whole CMA-ES run.

    python benchmarks/fullbody_speed.py [--workers 2] [--generations 100] [--rounds 3]

For the Hill-muscle and the torque FullBody (symmetric legs, the registered
``FullBodySquat-{muscle,torque}-v0``), in one run:

* a generation: 36 squats of 0.9 s (c = 0.3 s knots from CMA-ES's first population) simulated
  by the problem's batched simulator (``make_simulator``: the Hill batch's compiled loop over
  threads for the muscle, ``mujoco.rollout`` over threads for torque; the measurement below
  predates the compiled loop: the muscle then ran in a process pool) and scored; rollouts/s, the
  median over ``--rounds`` (after one warm-up generation that also compiles the kernels);
* a CMA-ES run: ``--generations`` generations of 36 (the paper's 36 x 100), wall time. On a
  loaded machine pass fewer generations: the wall time is also extrapolated linearly to 100
  generations (a generation's cost does not depend on its number), and the output says which.

The muscle / torque ratio of the run times is the issue's target (muscle within 3x).

Measured 2026-12-15 on the shared 2-core machine (load 14.8 from other jobs, so absolute rates
are low; rerun both in one call before comparing), ``--workers 2 --generations 3 --rounds 2``::

    muscle  generation of 36 squats:     2.6 rollouts/s | CMA-ES 36 x 3:    38.9 s (best cost 172.59) -> 36 x 100 extrapolated:  1295.2 s
    torque  generation of 36 squats:     5.6 rollouts/s | CMA-ES 36 x 3:    19.1 s (best cost 582.93) -> 36 x 100 extrapolated:   636.4 s
    muscle / torque run time: 2.04x (target <= 3x: met)

2026-12-21 (issue 13), the torque FullBody now built without the 20 muscle tendons it does not
use (``Morphology.reads_tendons``; the same motion bit for bit), ``--generations 3 --rounds 2``
before and after, back to back on the quiet machine (load 2.1)::

    before  torque  generation of 36 squats:    38.4 rollouts/s | ... (best cost 509.05) -> 95.7 s
    after   torque  generation of 36 squats:    62.2 rollouts/s | ... (best cost 509.05) -> 58.7 s
            muscle  generation of 36 squats:    31.0 / 35.1 rollouts/s (best cost 172.59)
    muscle / torque run time: 1.26x before, 1.80x after (target <= 3x: met)
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from myomorph.optim import cmaes
from myomorph.optim.problem import ControlProblem


def generation_rate(problem: ControlProblem, rounds: int, popsize: int = 36) -> float:
    rng = np.random.default_rng(0)
    x = np.clip(0.5 + 0.2 * rng.standard_normal((popsize, problem.dim)), 0, 1)
    problem.evaluate(x)  # warm-up (numba compile, pool start)
    rates = []
    for _ in range(rounds):
        start = time.perf_counter()
        problem.evaluate(x)
        rates.append(popsize / (time.perf_counter() - start))
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--c", type=float, default=0.3)
    args = parser.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load "
        f"{os.getloadavg()[0]:.1f}; workers {args.workers}"
    )
    results = {}
    for morphology in ("muscle", "torque"):
        problem = ControlProblem({"task": "FullBodySquat", "morphology": morphology}, c=args.c, workers=args.workers)
        try:
            rate = generation_rate(problem, args.rounds)
            start = time.perf_counter()
            state = cmaes.optimize(problem, generations=args.generations, popsize=36, seed=1)
            wall = time.perf_counter() - start
        finally:
            problem.close()
        per100 = wall / args.generations * 100
        results[morphology] = per100
        print(
            f"{morphology:7s} generation of 36 squats: {rate:7.1f} rollouts/s | CMA-ES 36 x {args.generations}: "
            f"{wall:7.1f} s (best cost {state.best_cost:.2f})"
            + ("" if args.generations == 100 else f" -> 36 x 100 extrapolated: {per100:7.1f} s")
        )
    ratio = results["muscle"] / results["torque"]
    print(f"muscle / torque run time: {ratio:.2f}x (target <= 3x: {'met' if ratio <= 3 else 'NOT met'})")


if __name__ == "__main__":
    main()
