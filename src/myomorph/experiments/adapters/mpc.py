"""The ``mpc`` learner: CMA-ES warm start (checkpointed), then MPC on a possibly loaded plant
(config: :class:`~myomorph.optim.config.MPCConfig`).

The MPC phase is not checkpointed: an interrupted run repeats it from the finished warm start.
Writes ``mpc_trajectory.npz`` (plant and open-loop joint trajectories, controls, the cost over
time), which :mod:`myomorph.report.mpc` draws.
"""

from __future__ import annotations

import numpy as np

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop
from myomorph.experiments.adapters.cmaes import REPORT, optimise_with_checkpoints, resolve_seeds
from myomorph.experiments.learners import learner
from myomorph.optim.config import MPCConfig
from myomorph.optim.mpc import closed_loop, cost_over_time
from myomorph.optim.problem import ControlProblem, task_cost
from myomorph.perturbations import AddedMass


@learner(config=MPCConfig, report=REPORT)
def run_mpc(config: dict, run) -> dict:
    """CMA-ES warm start, then MPC on the plant (``load_mass`` kg on ``load_body`` at ``load_pos``)."""
    cfg = resolve_seeds(MPCConfig.from_dict(config), run)
    problem = ControlProblem.from_config(cfg)
    try:
        warm = optimise_with_checkpoints(problem, cfg, run)
        plan = problem.param.controls(warm.best_x)[0]
    finally:
        problem.close()
    args = cfg.env_args()
    plant = dict(args)
    if cfg.load_mass > 0:
        plant["perturbations"] = [AddedMass(cfg.load_body, cfg.load_mass, tuple(cfg.load_pos))]
    cost = task_cost(make_env(**args))
    open_loop = EnvLoop(make_env(**plant), cfg.reset_seed).simulate(plan[None])
    open_loop_cost = float(np.asarray(cost(open_loop)[0])[0])
    result = closed_loop(
        args, plan, t_pred=cfg.t_pred, knot=cfg.knot, maxeval=cfg.maxeval or None,
        plant_args=plant, seed=cfg.reset_seed, cost=cost, divergence_penalty=cfg.divergence_penalty,
        progress=lambda k, n: run.progress(k, n, unit="mpc step"), tail=cfg.tail,
    )
    np.savez(run.run_dir / "mpc_trajectory.npz", qpos=result.trajectory.qpos[0], qvel=result.trajectory.qvel[0],
             controls=result.controls, open_loop_qpos=open_loop.qpos[0], plan=plan,
             cost_over_time=cost_over_time(result.trajectory, cost), dt=result.trajectory.dt)
    return {
        "warm_start_cost": warm.best_cost, "open_loop_cost_on_plant": open_loop_cost,
        "mpc_cost": result.cost, "mpc_evaluations": result.evaluations, "mpc_wall_time": result.wall_time,
        "warm_start_evaluations": warm.evaluations, "load_mass": cfg.load_mass,
        "mpc_minus_open_loop": result.cost - open_loop_cost,
        "diverged": bool(result.trajectory.diverged[0]),
    }
