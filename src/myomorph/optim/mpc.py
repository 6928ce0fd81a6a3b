"""Model predictive control: CMA-ES warm start, then a receding horizon solved with BOBYQA.

At every control step (``control_dt``, the env's step: 0.01 s) the controller predicts
``t_pred`` seconds ahead with its own (nominal) model from the plant's measured state, improves
the plan over that window with BOBYQA (nlopt ``LN_BOBYQA``), and applies the first control. The
plant may differ from the prediction model (e.g. an unknown mass on the forearm).

Keeping the horizon tractable: the decision variables are not the 30-50 raw control steps per
actuator of a horizon but *corrections* to the current plan on coarse knots every ``knot``
seconds (default 0.1 s, held; the warm start's open-loop knots are ``c`` apart), in normalised action units within [-1, 1]:
u = clip(plan + delta(knot) * (high - low)). Starting from delta = 0, each solve begins at the
warm-start plan shifted in time, and its result becomes the plan for the next steps. With
t_pred = 0.3 s that is 3 knots per actuator (6 for the torque arm, 18 for six muscles). BOBYQA
needs 2n + 1 evaluations to build its first quadratic model (with fewer it only probes single
coordinates), so the budget per control step is 2n + 1 + ``maxeval_extra`` (default 20) for the
window's n, or an absolute ``maxeval``, which must then be at least 2n + 1.

The cost of a candidate is the task's episodic cost of the executed prefix (measured plant
states) joined with the prediction, so path costs and terminal-style costs (the ball's largest
velocity) are both handled; nlopt can return points a round-off outside the bounds, which are
clipped before reuse.

Closing the loop (``tail="plan"``, the default): a greedy window (``tail="none"``) scores a
candidate only up to ``t + t_pred`` and ignores what its end state costs afterwards, so it can
trade the rest of the episode for the next 0.2 s (at the quick budget it made the muscle arm
worse than its own open-loop plan). With the plan as tail, each candidate is predicted over the
optimised window *and then the rest of the current plan to the episode's end* (a shrinking
horizon with the plan as terminal cost-to-go), and scored by the whole episode's cost. Only the
window's knots are decision variables, so t_pred keeps its meaning (the optimised window). The
solve starts from delta = 0, which is the current plan itself, and keeps it unless BOBYQA found
a strictly lower predicted cost. On the nominal plant (prediction model = plant, deterministic)
the predicted cost of the plan is then exactly the cost it will achieve, so by induction over
the steps the closed-loop cost is never above the warm-start plan's (tests/test_mpc_closed_loop.py);
on a perturbed plant each solve re-plans the window from the measured state, with the plan as
the best guess of what follows.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import nlopt
import numpy as np

from myomorph.envs import make_env
from myomorph.envs.batch import Trajectories, make_simulator
from myomorph.optim.config import MPCConfig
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


TAILS = ("plan", "none")
#: BOBYQA's initial step (rhobeg) in normalised correction units.
INITIAL_STEP = 0.05


def _solve_window(
    predictor,
    cost: CostFunction,
    prefix: Trajectories,
    initial: dict,
    base: np.ndarray,
    h: int,
    per_knot: int,
    low: np.ndarray,
    high: np.ndarray,
    maxeval: int | None,
    maxeval_extra: int,
    divergence_penalty: float,
    prefetch: bool = True,
) -> tuple[np.ndarray, float, int]:
    """One receding-horizon solve: BOBYQA over corrections of the plan's first ``h`` steps on
    knots every ``per_knot`` control steps, predicted from the plant state ``initial`` through
    all of ``base`` (the window, then the tail that stays fixed; ``base`` may be the window alone).

    Returns the new ``base`` (the plan kept unless a candidate predicted strictly less cost),
    the predicted cost of what is returned and the evaluations used.
    """
    n_act = base.shape[1]
    n_knots = -(-h // per_knot)
    n = n_knots * n_act
    if maxeval and maxeval < 2 * n + 1:
        raise ValueError(
            f"MPC: maxeval {maxeval} is below the 2n + 1 = {2 * n + 1} evaluations BOBYQA needs for its first "
            f"model (n = {n_knots} knots x {n_act} commands); raise maxeval or set maxeval_extra instead"
        )
    evaluations = 0
    best = {"value": np.inf, "delta": np.zeros(n)}

    def controls_of(delta: np.ndarray) -> np.ndarray:
        out = base.copy()
        d = np.repeat(delta.reshape(n_knots, n_act), per_knot, axis=0)[:h]
        out[:h] = np.clip(base[:h] + d * (high - low), low, high)
        return out

    def predict(deltas: np.ndarray) -> list[float]:
        """Predicted episode costs of a batch of corrections, simulated in one call.

        The cost is taken per rollout: a task's reductions over a batch may round differently
        from the same rollout alone, and a prefetched value must be the one nlopt would get."""
        pred = predictor.simulate(np.stack([controls_of(d) for d in deltas]), initial)
        values = []
        for i in range(len(deltas)):
            one = _join(prefix, pred.rollout(i))
            value = float(np.asarray(cost(one)[0])[0])
            values.append(divergence_penalty if pred.diverged[i] or not np.isfinite(value) else value)
        return values

    # BOBYQA's first 2n + 1 points are known before it starts: the start and +-rhobeg along each
    # coordinate. Predicting them in one batched call (the Hill kernel vectorises over rollouts,
    # mujoco.rollout over threads) is several times faster than one call each; nlopt's requests
    # are then answered from this table (exact match; + 0.0 folds -0.0 into 0.0).
    known = {}
    if prefetch:
        starts = np.vstack([np.zeros(n), INITIAL_STEP * np.eye(n), -INITIAL_STEP * np.eye(n)])
        known = {(d + 0.0).tobytes(): v for d, v in zip(starts, predict(starts))}

    def objective(delta, grad):
        nonlocal evaluations
        evaluations += 1
        delta = np.clip(delta, -1, 1) + 0.0
        value = known.pop(delta.tobytes(), None)
        value = float(predict(delta[None])[0]) if value is None else float(value)
        if value < best["value"]:  # the first evaluation is delta = 0: the plan itself
            best["value"], best["delta"] = value, delta.copy()
        return value

    opt = nlopt.opt(nlopt.LN_BOBYQA, n)
    opt.set_lower_bounds(-np.ones(n))
    opt.set_upper_bounds(np.ones(n))
    opt.set_initial_step(INITIAL_STEP)
    opt.set_maxeval(maxeval or 2 * n + 1 + maxeval_extra)
    opt.set_min_objective(objective)
    try:
        opt.optimize(np.zeros(n))
    except (nlopt.RoundoffLimited, RuntimeError):  # keep the best point seen when BOBYQA gives up
        pass
    if evaluations == 0:
        objective(np.zeros(n), None)
    return controls_of(best["delta"]), best["value"], evaluations


def closed_loop(
    env_args: dict,
    plan: np.ndarray,
    t_pred: float = MPCConfig.t_pred,
    knot: float = MPCConfig.knot,
    maxeval: int | None = None,
    plant_args: dict | None = None,
    seed: int = MPCConfig.reset_seed,
    cost: CostFunction | None = None,
    divergence_penalty: float = MPCConfig.divergence_penalty,
    progress: Callable[[int, int], None] | None = None,
    tail: str = MPCConfig.tail,
    maxeval_extra: int = MPCConfig.maxeval_extra,
    prefetch: bool = True,
    resume: dict | None = None,
    on_step: Callable[[dict], None] | None = None,
) -> MPCResult:
    """Run MPC on a plant from its reset state (defaults: :class:`~myomorph.optim.config.MPCConfig`'s).

    Args:
        env_args: ``make_env`` arguments of the prediction model.
        plan: (steps, n_act) warm-start controls, one per control step (e.g. a CMA-ES solution).
        t_pred: prediction horizon (s).
        knot: spacing of the correction knots over the horizon (s).
        maxeval: BOBYQA evaluations per control step, at least 2n + 1 for the window's n decision
            variables (default: 2n + 1 + ``maxeval_extra``).
        plant_args: ``make_env`` arguments of the plant (default: the prediction model's).
        seed: reset seed (both start from the same state).
        cost: the episodic cost; default the task's ``episode_cost``.
        divergence_penalty: finite cost of a diverged prediction.
        progress: called with (step, steps).
        tail: ``"plan"`` (default): predict each candidate window followed by the rest of the
            plan to the episode's end and score the whole episode; ``"none"``: predict and
            score only up to the window's end (greedy). See the module docstring.
        maxeval_extra: evaluations after BOBYQA's 2n + 1 model-building ones, when ``maxeval``
            is not given.
        prefetch: predict BOBYQA's 2n + 1 initial points of each solve in one batched simulator
            call (same numbers, faster); False evaluates every point on its own.
        on_step: called after every control step with the loop's state (a dict of arrays and
            numbers: the plan, the applied controls, the plant's state, the counters), for a
            checkpoint.
        resume: such a state: continue the loop from there, with the same numbers as a run
            that was never interrupted (the predictions are a pure function of their inputs).
    """
    if not t_pred > 0 or not knot > 0:
        raise ValueError(f"t_pred and knot must be positive, got {t_pred!r}, {knot!r}")
    if maxeval_extra < 0:
        raise ValueError(f"maxeval_extra must be >= 0, got {maxeval_extra!r}")
    if tail not in TAILS:
        raise ValueError(f"tail must be one of {TAILS}, got {tail!r}")
    model_env = make_env(**env_args)
    plant = make_env(**(plant_args or env_args))
    if plant.action_space.shape != model_env.action_space.shape:
        raise ValueError("plant and prediction model must have the same action space")
    cost = cost or task_cost(model_env)
    predictor = make_simulator(env_args, seed, workers=1)  # rollout / the Hill batch kernel: exact, one thread
    low, high = model_env.action_space.low, model_env.action_space.high
    plan = np.clip(np.array(plan, dtype=float), low, high)
    steps = plan.shape[0]
    control_dt = model_env.dt
    horizon = max(1, int(round(t_pred / control_dt)))
    per_knot = max(1, int(round(knot / control_dt)))

    plant.reset(seed=seed)
    qpos, qvel, sens = [plant.data.qpos.copy()], [plant.data.qvel.copy()], [plant.data.sensordata.copy()]
    diverged, first = False, 0
    evaluations, solve_costs, start = 0, [], time.perf_counter()
    applied = np.zeros_like(plan)
    if resume is not None:
        first, diverged, evaluations = int(resume["step"]), bool(resume["diverged"]), int(resume["evaluations"])
        plan, applied = np.array(resume["plan"]), np.array(resume["applied"])
        qpos, qvel, sens = ([row.copy() for row in resume[key]] for key in ("qpos", "qvel", "sens"))
        solve_costs = list(resume["solve_costs"])
        start -= float(resume["wall_time"])
        plant.set_sim_state(resume["plant"])
    for k in range(first, steps if not diverged else first):
        h = min(horizon, steps - k)
        prefix = Trajectories(
            np.array(qpos)[None], np.array(qvel)[None], np.array(sens)[None], np.array([diverged]), control_dt
        )
        end = steps if tail == "plan" else k + h
        window, solve_cost, used = _solve_window(
            predictor,
            cost,
            prefix,
            plant.get_sim_state(),
            plan[k:end],
            h,
            per_knot,
            low,
            high,
            maxeval,
            maxeval_extra,
            divergence_penalty,
            prefetch,
        )
        evaluations += used
        solve_costs.append(solve_cost)
        plan[k:end] = window
        applied[k] = plan[k]
        info = plant.step(applied[k])[4]
        diverged = diverged or info["diverged"]
        qpos.append(plant.data.qpos.copy())
        qvel.append(plant.data.qvel.copy())
        sens.append(plant.data.sensordata.copy())
        if on_step:
            on_step(
                dict(
                    step=k + 1,
                    diverged=diverged,
                    evaluations=evaluations,
                    plan=plan.copy(),
                    applied=applied.copy(),
                    qpos=np.array(qpos),
                    qvel=np.array(qvel),
                    sens=np.array(sens),
                    solve_costs=list(solve_costs),
                    wall_time=time.perf_counter() - start,
                    plant=plant.get_sim_state(),
                )
            )
        if progress:
            progress(k + 1, steps)
        if diverged:
            break
    traj = Trajectories(
        np.array(qpos)[None], np.array(qvel)[None], np.array(sens)[None], np.array([diverged]), control_dt
    )
    final = float(np.asarray(cost(traj)[0])[0])
    final = divergence_penalty if diverged or not np.isfinite(final) else final
    return MPCResult(traj, applied, final, evaluations, time.perf_counter() - start, solve_costs)


def cost_over_time(traj: Trajectories, cost: CostFunction) -> np.ndarray:
    """The task cost of the executed trajectory up to each control step (the paper's Fig. 7 curves)."""
    out = []
    for k in range(1, traj.qpos.shape[1]):
        prefix = Trajectories(
            traj.qpos[:, : k + 1], traj.qvel[:, : k + 1], traj.sensordata[:, : k + 1], traj.diverged, traj.dt
        )
        out.append(float(np.asarray(cost(prefix)[0])[0]))
    return np.array(out)
