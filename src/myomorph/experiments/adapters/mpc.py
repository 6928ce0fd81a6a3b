"""The ``mpc`` learner: CMA-ES warm start (checkpointed), then MPC on a possibly loaded plant
(config: :class:`~myomorph.optim.config.MPCConfig`).

The closed loop is checkpointed after every control step (``mpc.ckpt.pkl``, with the warm-start
plan it belongs to): an interrupted run resumes it at the step where it stopped, with the same
numbers as an uninterrupted run (a changed warm start starts the loop over).
Writes ``mpc_trajectory.npz`` (plant and open-loop joint trajectories, controls, the cost over
time; for a body with a free root also ``hip_height``, ``open_loop_hip_height`` and the hip
force), which :mod:`myomorph.report.mpc` and :mod:`myomorph.report.squat_force` draw.
"""

from __future__ import annotations

import mujoco
import numpy as np

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop
from myomorph.experiments.adapters.cmaes import REPORT, optimise_with_checkpoints, resolve_seeds
from myomorph.experiments.learners import learner
from myomorph.optim.config import MPCConfig
from myomorph.optim.mpc import closed_loop, cost_over_time
from myomorph.optim.problem import ControlProblem, task_cost


@learner(config=MPCConfig, report=REPORT)
def run_mpc(config: dict, run) -> dict:
    """CMA-ES warm start, then MPC on the plant (``load_mass`` kg on ``load_body`` at ``load_pos``,
    ``hip_force`` N on ``hip_force_body`` during ``hip_force_window``)."""
    cfg = resolve_seeds(MPCConfig.from_dict(config), run)
    problem = ControlProblem.from_config(cfg)
    try:
        warm = optimise_with_checkpoints(problem, cfg, run)
        plan = problem.param.controls(warm.best_x)[0]
    finally:
        problem.close()
    args = cfg.env_args()
    plant = dict(args)
    if cfg.plant_perturbations():
        plant["perturbations"] = cfg.plant_perturbations()
    model_env = make_env(**args)
    cost = task_cost(model_env)
    open_loop = EnvLoop(make_env(**plant), cfg.reset_seed).simulate(plan[None])
    open_loop_cost = float(np.asarray(cost(open_loop)[0])[0])
    saved = run.load_phase_checkpoint("mpc")
    resume = saved["state"] if saved is not None and np.array_equal(saved["warm_plan"], plan) else None
    result = closed_loop(
        args,
        plan,
        t_pred=cfg.t_pred,
        knot=cfg.knot,
        maxeval=cfg.maxeval or None,
        maxeval_extra=cfg.maxeval_extra,
        plant_args=plant,
        seed=cfg.reset_seed,
        cost=cost,
        divergence_penalty=cfg.divergence_penalty,
        progress=lambda k, n: run.progress(k, n, unit="mpc step"),
        tail=cfg.tail,
        resume=resume,
        on_step=lambda state: run.save_phase_checkpoint("mpc", {"warm_plan": plan, "state": state}),
    )
    extra = {}
    model = model_env.model
    if model.njnt and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE:  # a free root: its height (Fig. 9)
        extra = {
            "hip_height": result.trajectory.qpos[0][:, 2],
            "open_loop_hip_height": open_loop.qpos[0][:, 2],
            "hip_force": np.asarray(cfg.hip_force),
            "hip_force_window": np.asarray(cfg.hip_force_window),
        }
    np.savez(
        run.run_dir / "mpc_trajectory.npz",
        qpos=result.trajectory.qpos[0],
        qvel=result.trajectory.qvel[0],
        controls=result.controls,
        open_loop_qpos=open_loop.qpos[0],
        plan=plan,
        cost_over_time=cost_over_time(result.trajectory, cost),
        dt=result.trajectory.dt,
        **extra,
    )
    return {
        "warm_start_cost": warm.best_cost,
        "open_loop_cost_on_plant": open_loop_cost,
        "mpc_cost": result.cost,
        "mpc_evaluations": result.evaluations,
        "mpc_wall_time": result.wall_time,
        "warm_start_evaluations": warm.evaluations,
        "load_mass": cfg.load_mass,
        "hip_force": list(cfg.hip_force),
        "mpc_minus_open_loop": result.cost - open_loop_cost,
        "diverged": bool(result.trajectory.diverged[0]),
    }
