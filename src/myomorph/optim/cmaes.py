"""Open-loop optimal control with CMA-ES (pycma), resumable generation by generation.

pycma's traps, handled here: by default it samples from NumPy's global RNG, which it seeds at
construction (a seed of 0 or None meaning "from the clock"), so anything else drawing from that
RNG changes the run, and a pickled strategy silently samples from a detached copy of it. We give
each strategy its own ``RandomState`` (pycma's ``randn`` option), seeded from the run's nonzero
seed and pickled with the strategy, so a run is reproducible and resumes exactly whatever else
happens in the process. ``verb_log`` writes ``outcmaes/`` unless turned off (it is).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import cma
import numpy as np

from myomorph.optim.config import OCConfig
from myomorph.optim.problem import ControlProblem


@dataclass
class CMAState:
    """Everything needed to continue a CMA-ES run exactly where it stopped."""

    es: cma.CMAEvolutionStrategy
    generation: int = 0
    best_cost: float = float("inf")
    best_x: np.ndarray | None = None
    evaluations: int = 0
    diverged: int = 0
    wall_time: float = 0.0
    history: list[dict] = field(default_factory=list)


def start(dim: int, x0: float | np.ndarray, sigma: float, popsize: int, seed: int) -> CMAState:
    """A fresh CMA-ES state over [0, 1]^dim.

    Raises:
        ValueError: on a non-positive sigma or population, or seed 0.
    """
    if not sigma > 0:
        raise ValueError(f"sigma must be positive, got {sigma!r}")
    if popsize < 2:
        raise ValueError(f"popsize must be at least 2, got {popsize!r}")
    if not seed:
        raise ValueError("the CMA-ES seed must be nonzero (pycma takes 0 as 'seed from the clock')")
    x0 = np.broadcast_to(np.asarray(x0, dtype=float), (dim,)).copy()
    rng = np.random.RandomState(int(seed))
    opts = {
        "popsize": popsize,
        "randn": rng.randn,
        "bounds": [0.0, 1.0],
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
        "tolfun": 0.0,
        "tolx": 0.0,
        "tolfunhist": 0.0,
        "tolstagnation": int(1e9),
        "tolflatfitness": int(1e9),
    }
    es = cma.CMAEvolutionStrategy(x0, sigma, opts)
    return CMAState(es=es)


def step(state: CMAState, problem: ControlProblem) -> dict:
    """Run one generation: ask, evaluate, tell; returns the generation's log row."""
    start_time = time.perf_counter()
    xs = state.es.ask()
    costs, _ = problem.evaluate(np.array(xs))
    state.es.tell(xs, costs.tolist())
    best = int(np.argmin(costs))
    if costs[best] < state.best_cost:
        state.best_cost, state.best_x = float(costs[best]), np.array(xs[best])
    state.generation += 1
    state.evaluations += len(costs)
    state.diverged += int(np.sum(costs == problem.divergence_penalty))
    state.wall_time += time.perf_counter() - start_time
    row = {
        "generation": state.generation,
        "evaluations": state.evaluations,
        "best_cost": state.best_cost,
        "generation_best": float(costs[best]),
        "mean_cost": float(np.mean(costs)),
        "sigma": float(state.es.sigma),
        "diverged": state.diverged,
        "wall_time": state.wall_time,
    }
    state.history.append(row)
    return row


def optimize(
    problem: ControlProblem,
    generations: int = OCConfig.generations,
    popsize: int = OCConfig.popsize,
    sigma: float = OCConfig.sigma,
    x0: float | np.ndarray = OCConfig.x0,
    seed: int = 1,
    callback: Callable[[CMAState, dict], None] | None = None,
    state: CMAState | None = None,
) -> CMAState:
    """Minimise the problem's cost; continue ``state`` when given (defaults: :class:`OCConfig`'s).

    Args:
        problem: the open-loop control problem.
        generations: total generations (a resumed state runs the remaining ones).
        popsize, sigma, x0: CMA-ES population, initial step size and mean (normalised units).
        seed: nonzero pycma seed.
        callback: called after every generation with the state and the log row (checkpoints,
            metrics, progress).
        state: a state to continue (from a checkpoint).
    """
    if state is None:
        state = start(problem.dim, x0, sigma, popsize, seed)
    while state.generation < generations:
        row = step(state, problem)
        if callback:
            callback(state, row)
    return state
