"""``toy-cmaes``: CMA-ES on a shifted test function; the runner's test learner and a template.

It shows what a real learner does: derive every random stream from the run's seed, log one
metrics row per generation, checkpoint everything a resume needs each generation, resume
from the checkpoint, and return a small JSON result.

pycma traps handled here: ``seed`` 0 or None means "seed from the clock", so a nonzero seed is
drawn from the run's stream; constructing ``CMAEvolutionStrategy`` seeds numpy's global RNG,
which pycma then samples from, so its state goes into the checkpoint and is restored;
``verb_log=0`` stops it writing ``outcmaes/``. (Unpickled, the strategy samples from its own
copy of that RandomState, pickled along with ``opts['randn']``; restoring the global state
keeps any other user of numpy's global RNG on the uninterrupted run's track.)
"""

from __future__ import annotations

import os
import time

import numpy as np

from .context import RunContext
from .learners import learner

DEFAULTS = {
    "function": "rosenbrock",  # "rosenbrock" or "sphere"
    "dim": 4,
    "generations": 30,
    "popsize": 8,
    "sigma0": 0.3,
    "shift": 0.5,  # the optimum moves by this much in every coordinate
    "fail_at": -1,  # raise RuntimeError at this generation (test aid; < 0: never)
    "crash_at": -1,  # kill the process at this generation (test aid; < 0: never)
    "sleep": 0.0,  # seconds of sleep per generation (test aid: makes runs last)
}

# Test aid: an attempt that computes the last generation appends "<pid> <generations it
# computed>" here after its last checkpoint; a resume that has nothing left to compute does not.
COMPLETIONS = "completions.log"


def _objective(name: str, shift: float):
    if name == "sphere":
        return lambda x: float(np.sum((x - shift) ** 2))
    if name == "rosenbrock":

        def rosenbrock(x):
            z = x - shift + 1.0  # optimum at x = shift
            return float(np.sum(100.0 * (z[1:] - z[:-1] ** 2) ** 2 + (1.0 - z[:-1]) ** 2))

        return rosenbrock
    raise ValueError(f"toy-cmaes: unknown function {name!r} (sphere, rosenbrock)")


@learner(defaults=DEFAULTS, report={"metrics": ["best_cost"], "x": "evaluations", "logy": True})
def run_toy_cmaes(config: dict, run: RunContext) -> dict:
    import cma

    f = _objective(config["function"], config["shift"])
    generations = int(config["generations"])
    state = run.load_checkpoint()
    if state is None:
        rng = run.rng("toy-cmaes")
        x0 = rng.uniform(-1.0, 1.0, size=int(config["dim"]))
        opts = {
            "seed": int(rng.integers(1, 2**31 - 1)),
            "popsize": int(config["popsize"]),
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        es = cma.CMAEvolutionStrategy(x0, float(config["sigma0"]), opts)
        state = {
            "es": es,
            "generation": 0,
            "evaluations": 0,
            "best_cost": float("inf"),
            "best_x": x0.tolist(),
            "wall": 0.0,
        }
    else:
        np.random.set_state(state["np_random"])
    es, first = state["es"], state["generation"]
    for gen in range(first, generations):
        t0 = time.perf_counter()
        if gen == config["fail_at"]:
            raise RuntimeError(f"toy-cmaes: fail_at={gen} reached")
        if gen == config["crash_at"]:
            os._exit(13)
        xs = es.ask()
        costs = [f(x) for x in xs]
        es.tell(xs, costs)
        i = int(np.argmin(costs))
        if costs[i] < state["best_cost"]:
            state["best_cost"], state["best_x"] = float(costs[i]), np.asarray(xs[i]).tolist()
        if config["sleep"] > 0:
            time.sleep(config["sleep"])
        state["generation"] = gen + 1
        state["evaluations"] += len(xs)
        wall = time.perf_counter() - t0
        state["wall"] += wall
        run.log_metrics(
            {
                "generation": gen + 1,
                "evaluations": state["evaluations"],
                "best_cost": state["best_cost"],
                "mean_cost": float(np.mean(costs)),
                "sigma": float(es.sigma),
                "wall_s": wall,
            }
        )
        state["np_random"] = np.random.get_state()
        run.save_checkpoint(state)
        run.progress(gen + 1, generations, unit="gen")
    computed = generations - first
    if computed > 0:
        with open(run.run_dir / COMPLETIONS, "a") as fh:
            fh.write(f"{os.getpid()} {computed}\n")
    return {
        "best_cost": state["best_cost"],
        "best_x": state["best_x"],
        "generations": state["generation"],
        "evaluations": state["evaluations"],
        "final_sigma": float(es.sigma),
        "final_mean": np.asarray(es.mean).tolist(),
    }
