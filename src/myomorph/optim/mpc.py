"""Model predictive control: CMA-ES warm start, then a receding horizon solved with BOBYQA.

At every control step (c = the env's control step, 0.01 s) the controller predicts
``t_pred`` seconds ahead with its own (nominal) model from the plant's measured state, improves
the plan over that window with BOBYQA (nlopt ``LN_BOBYQA``), and applies the first control. The
plant may differ from the prediction model (e.g. an unknown mass on the forearm).

Keeping the horizon tractable: the decision variables are not the 30-50 raw control steps per
actuator of a horizon but *corrections* to the current plan on coarse knots every ``knot``
seconds (default 0.1 s, held), in normalised action units within [-1, 1]:
u = clip(plan + delta(knot) * (high - low)). Starting from delta = 0, each solve begins at the
warm-start plan shifted in time, and its result becomes the plan for the next steps. With
t_pred = 0.3 s that is 3 knots per actuator (6 for the torque arm, 18 for six muscles); BOBYQA
needs 2n + 1 evaluations to build its first model, so ``maxeval`` defaults to 2n + 1 + 20.

The cost of a candidate is the task's episodic cost of the executed prefix (measured plant
states) joined with the predicted window, so path costs and terminal-style costs (the ball's
largest velocity) are both handled; nlopt can return points a round-off outside the bounds,
which are clipped before reuse.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import nlopt
import numpy as np

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop, NativeBatch, Trajectories
from myomorph.optim.problem import CostFunction, task_cost


@dataclass
class MPCResult:
    """The closed-loop run on the plant."""

    trajectory: Trajectories  # the plant's executed trajectory (one rollout)
    controls: np.ndarray  # (steps, n_act) applied controls
    cost: float  # the task cost of the executed trajectory
    evaluations: int
    wall_time: float
    solve_costs: list[float] = field(default_factory=list)


def _join(prefix: Trajectories, predicted: Trajectories) -> Trajectories:
    """Executed prefix (one rollout) followed by each predicted window (its first state dropped)."""
    pop = len(predicted)
    rep = lambda a: np.broadcast_to(a, (pop, *a.shape[1:]))  # noqa: E731
    return Trajectories(
        np.concatenate([rep(prefix.qpos), predicted.qpos[:, 1:]], axis=1),
        np.concatenate([rep(prefix.qvel), predicted.qvel[:, 1:]], axis=1),
        np.concatenate([rep(prefix.sensordata), predicted.sensordata[:, 1:]], axis=1),
        predicted.diverged | prefix.diverged[0],
        predicted.dt,
    )


def closed_loop(
    env_args: dict,
    plan: np.ndarray,
    t_pred: float = 0.3,
    knot: float = 0.1,
    maxeval: int | None = None,
    plant_args: dict | None = None,
    seed: int = 0,
    cost: CostFunction | None = None,
    divergence_penalty: float = 1e6,
    progress: Callable[[int, int], None] | None = None,
) -> MPCResult:
    """Run MPC on a plant from its reset state.

    Args:
        env_args: ``make_env`` arguments of the prediction model.
        plan: (steps, n_act) warm-start controls at the control step (e.g. a CMA-ES solution).
        t_pred: prediction horizon (s).
        knot: spacing of the correction knots over the horizon (s).
        maxeval: BOBYQA evaluations per control step (default 2n + 1 + 20).
        plant_args: ``make_env`` arguments of the plant (default: the prediction model's).
        seed: reset seed (both start from the same state).
        cost: the episodic cost; default the task's ``episode_cost``.
        divergence_penalty: finite cost of a diverged prediction.
        progress: called with (step, steps).
    """
    if not t_pred > 0 or not knot > 0:
        raise ValueError(f"t_pred and knot must be positive, got {t_pred!r}, {knot!r}")
    model_env = make_env(**env_args)
    plant = make_env(**(plant_args or env_args))
    if plant.action_space.shape != model_env.action_space.shape:
        raise ValueError("plant and prediction model must have the same action space")
    cost = cost or task_cost(model_env)
    predictor = EnvLoop(model_env, seed) if model_env.morphology.python_step else NativeBatch(model_env, seed, nthread=1)
    low, high = model_env.action_space.low, model_env.action_space.high
    plan = np.clip(np.array(plan, dtype=float), low, high)
    steps, n_act = plan.shape
    dt = model_env.dt
    horizon = max(1, int(round(t_pred / dt)))
    per_knot = max(1, int(round(knot / dt)))

    plant.reset(seed=seed)
    qpos, qvel, sens = [plant.data.qpos.copy()], [plant.data.qvel.copy()], [plant.data.sensordata.copy()]
    diverged = False
    evaluations, solve_costs, start = 0, [], time.perf_counter()
    applied = np.zeros_like(plan)
    for k in range(steps):
        h = min(horizon, steps - k)
        n_knots = -(-h // per_knot)
        n = n_knots * n_act
        base = plan[k:k + h]
        prefix = Trajectories(np.array(qpos)[None], np.array(qvel)[None], np.array(sens)[None],
                              np.array([diverged]), dt)
        initial = plant.get_sim_state()

        def controls_of(delta: np.ndarray) -> np.ndarray:
            d = np.repeat(delta.reshape(n_knots, n_act), per_knot, axis=0)[:h]
            return np.clip(base + d * (high - low), low, high)

        def objective(delta, grad):
            nonlocal evaluations
            evaluations += 1
            pred = predictor.simulate(controls_of(np.clip(delta, -1, 1))[None], initial)
            c = float(np.asarray(cost(_join(prefix, pred))[0])[0])
            return divergence_penalty if pred.diverged[0] or not np.isfinite(c) else c

        opt = nlopt.opt(nlopt.LN_BOBYQA, n)
        opt.set_lower_bounds(-np.ones(n))
        opt.set_upper_bounds(np.ones(n))
        opt.set_initial_step(0.05)
        opt.set_maxeval(maxeval or 2 * n + 1 + 20)
        opt.set_min_objective(objective)
        try:
            best = np.clip(opt.optimize(np.zeros(n)), -1, 1)
            solve_costs.append(float(opt.last_optimum_value()))
        except (nlopt.RoundoffLimited, RuntimeError):  # keep the plan when BOBYQA gives up
            best = np.zeros(n)
            solve_costs.append(float("nan"))
        plan[k:k + h] = controls_of(best)
        applied[k] = plan[k]
        info = plant.step(applied[k])[4]
        diverged = diverged or info["diverged"]
        qpos.append(plant.data.qpos.copy())
        qvel.append(plant.data.qvel.copy())
        sens.append(plant.data.sensordata.copy())
        if progress:
            progress(k + 1, steps)
        if diverged:
            break
    traj = Trajectories(np.array(qpos)[None], np.array(qvel)[None], np.array(sens)[None], np.array([diverged]), dt)
    final = float(np.asarray(cost(traj)[0])[0])
    final = divergence_penalty if diverged or not np.isfinite(final) else final
    return MPCResult(traj, applied, final, evaluations, time.perf_counter() - start, solve_costs)


def cost_over_time(traj: Trajectories, cost: CostFunction) -> np.ndarray:
    """The task cost of the executed trajectory up to each control step (the paper's Fig. 7 curves)."""
    out = []
    for k in range(1, traj.qpos.shape[1]):
        prefix = Trajectories(traj.qpos[:, :k + 1], traj.qvel[:, :k + 1], traj.sensordata[:, :k + 1], traj.diverged, traj.dt)
        out.append(float(np.asarray(cost(prefix)[0])[0]))
    return np.array(out)


def plot_sweep(sweep_dir, out=None, by: str = "morphology"):
    """Cost over time of every MPC run of a sweep: mean +- std over seeds per value of ``by``
    (lines), one panel per combination of the other grid axes; log scale, as the paper's Fig. 7."""
    import json
    from collections import defaultdict
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep_dir = Path(sweep_dir)
    groups: dict[tuple, dict[str, list[np.ndarray]]] = defaultdict(lambda: defaultdict(list))
    dt = 0.01
    for run in sorted(p for p in sweep_dir.iterdir() if (p / "mpc_trajectory.npz").exists()):
        cell = json.loads((run / "config.json").read_text())["cell"]
        data = np.load(run / "mpc_trajectory.npz")
        dt = float(data["dt"])
        panel = tuple((k, v) for k, v in cell.items() if k != by)
        groups[panel][str(cell.get(by, "run"))].append(data["cost_over_time"])
    if not groups:
        raise FileNotFoundError(f"no MPC run in {sweep_dir} has mpc_trajectory.npz")
    colours = {"muscle": "tab:red", "torque": "tab:blue"}
    panels = sorted(groups)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), squeeze=False, constrained_layout=True)
    for ax, panel in zip(axes[0], panels):
        for label, curves in sorted(groups[panel].items()):
            arr = np.array(curves)
            t = dt * np.arange(1, arr.shape[1] + 1)
            mean, std = arr.mean(axis=0), arr.std(axis=0)
            ax.plot(t, mean, color=colours.get(label), label=f"{label} (n={len(arr)})")
            ax.fill_between(t, np.maximum(mean - std, 1e-12), mean + std, color=colours.get(label), alpha=0.2)
        ax.set(title=", ".join(f"{k}={v}" for k, v in panel) or "all", xlabel="time [s]", ylabel="cost so far", yscale="log")
        ax.legend(fontsize=7)
    fig.suptitle(f"{sweep_dir.name}: MPC cost over time on the plant, mean +- std (ddof=0) over seeds")
    out = Path(out) if out else sweep_dir / "report" / "mpc_cost_over_time.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def add_cli(subparsers) -> None:
    """``myomorph mpc-curves SWEEP_DIR``: the cost-over-time figure of an MPC sweep."""
    p = subparsers.add_parser("mpc-curves", help="cost over time of an MPC sweep's runs (Fig. 7 style)")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/mpc_cost_over_time.png)")
    p.add_argument("--by", default="morphology", help="grid axis drawn as lines")

    def command(args) -> int:
        print(f"figure: {plot_sweep(args.sweep_dir, args.out, args.by)}")
        return 0

    p.set_defaults(func=command)


def _learner_defaults() -> dict:
    from myomorph.optim.oc import OC_DEFAULTS

    return {**OC_DEFAULTS, "t_pred": 0.3, "knot": 0.1, "maxeval": 0,
            "load_mass": 0.0, "load_body": "forearm", "load_pos": [0.0, 0.0, 0.0]}


def run_mpc(config: dict, run) -> dict:
    """The ``mpc`` learner: CMA-ES warm start (checkpointed), then MPC on a possibly loaded plant.

    Config: the ``cmaes`` learner's keys (the warm start), plus ``t_pred`` (s), ``knot`` (s),
    ``maxeval`` (per control step, 0 = 2n + 1 + 20), and an unknown load on the plant:
    ``load_mass`` (kg, 0 = none) on ``load_body`` at ``load_pos`` (body frame). The MPC phase
    is not checkpointed: an interrupted run repeats it from the finished warm start.
    Writes ``mpc_trajectory.npz`` (plant and open-loop joint trajectories, controls).
    """
    from myomorph.optim.oc import build_problem, env_args, optimise_with_checkpoints
    from myomorph.perturbations import AddedMass

    problem = build_problem(config)
    try:
        warm = optimise_with_checkpoints(problem, config, run)
        plan = problem.param.controls(warm.best_x)[0]
    finally:
        problem.close()
    args = env_args(config)
    plant = dict(args)
    if config["load_mass"] > 0:
        plant["perturbations"] = [AddedMass(config["load_body"], config["load_mass"], tuple(config["load_pos"]))]
    cost = task_cost(make_env(**args))
    open_loop = EnvLoop(make_env(**plant), config["reset_seed"]).simulate(plan[None])
    open_loop_cost = float(np.asarray(cost(open_loop)[0])[0])
    result = closed_loop(
        args, plan, t_pred=config["t_pred"], knot=config["knot"], maxeval=config["maxeval"] or None,
        plant_args=plant, seed=config["reset_seed"], cost=cost,
        divergence_penalty=config["divergence_penalty"],
        progress=lambda k, n: run.progress(k, n, unit="mpc step"),
    )
    np.savez(run.run_dir / "mpc_trajectory.npz", qpos=result.trajectory.qpos[0], qvel=result.trajectory.qvel[0],
             controls=result.controls, open_loop_qpos=open_loop.qpos[0], plan=plan,
             cost_over_time=cost_over_time(result.trajectory, cost), dt=result.trajectory.dt)
    return {
        "warm_start_cost": warm.best_cost, "open_loop_cost_on_plant": open_loop_cost,
        "mpc_cost": result.cost, "mpc_evaluations": result.evaluations, "mpc_wall_time": result.wall_time,
        "warm_start_evaluations": warm.evaluations, "load_mass": config["load_mass"],
        "diverged": bool(result.trajectory.diverged[0]),
    }


def _register() -> None:
    from myomorph.experiments.learners import register_learner

    register_learner("mpc", defaults=_learner_defaults(),
                     report={"metrics": ["best_cost"], "x": "generation", "logy": False})(run_mpc)


_register()
