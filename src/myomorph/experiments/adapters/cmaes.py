"""The ``cmaes`` learner: open-loop optimal control with CMA-ES (config: :class:`~myomorph.optim.config.OCConfig`).

Logged per generation: best-so-far cost (the paper's curves), generation best, mean cost,
sigma, evaluations, diverged rollouts, wall time. The CMA-ES state is checkpointed after every
generation, so an interrupted run resumes exactly. Seeds: the optimiser's is the run's
``"cmaes"`` stream; the reset seed is ``reset_seed`` (or the run's ``"reset"`` stream when -1).
"""

from __future__ import annotations

import numpy as np

from myomorph.experiments.learners import learner
from myomorph.optim import cmaes
from myomorph.optim.config import OCConfig
from myomorph.optim.problem import ControlProblem

REPORT = {"metrics": ["best_cost"], "x": "generation", "logy": False}


def resolve_seeds(config: OCConfig, run) -> OCConfig:
    """The config with its reset seed drawn from the run's ``"reset"`` stream if it is -1."""
    return config.replace(reset_seed=run.int_seed("reset")) if config.reset_seed < 0 else config


def optimise_with_checkpoints(problem: ControlProblem, config: OCConfig, run, stream: str = "cmaes") -> cmaes.CMAState:
    """CMA-ES with the run's checkpoint, metrics and progress (shared by the cmaes and mpc learners)."""
    state = run.load_checkpoint()
    if state is not None:
        problem.evaluations, problem.diverged = state.evaluations, state.diverged

    def after_generation(st: cmaes.CMAState, row: dict) -> None:
        run.log_metrics(row)
        run.save_checkpoint(st)
        run.progress(st.generation, config.generations, unit="gen")

    return cmaes.optimize(
        problem,
        generations=config.generations,
        popsize=config.popsize,
        sigma=config.sigma,
        x0=config.x0,
        seed=run.int_seed(stream),
        callback=after_generation,
        state=state,
    )


def summarise(problem: ControlProblem, best_x: np.ndarray) -> dict:
    """The best solution's controls and final joint state; ``best_diverged`` when even the best
    rollout blew up (its final angles are then meaningless and reported as None)."""
    traj = problem.rollouts(best_x[None])
    joints = problem.env.body.joints
    diverged = bool(traj.diverged[0])
    final = {
        f"final_angle_{j}": None if diverged else float(traj.qpos[0, -1, problem.env.model.joint(j).qposadr[0]])
        for j in joints
    }
    return {"controls": problem.param.controls(best_x)[0], "best_diverged": diverged, **final}


@learner(config=OCConfig, report=REPORT)
def run_cmaes(config: dict, run) -> dict:
    """Open-loop optimal control with CMA-ES; writes ``best_controls.npy``."""
    cfg = resolve_seeds(OCConfig.from_dict(config), run)
    problem = ControlProblem.from_config(cfg)
    try:
        state = optimise_with_checkpoints(problem, cfg, run)
        summary = summarise(problem, state.best_x)
    finally:
        problem.close()
    np.save(run.run_dir / "best_controls.npy", summary.pop("controls"))
    return {
        "best_cost": state.best_cost,
        "generations": state.generation,
        "evaluations": state.evaluations,
        "diverged": state.diverged,
        "wall_time": state.wall_time,
        "dim": problem.dim,
        "best_x": state.best_x.tolist(),
        **summary,
    }
