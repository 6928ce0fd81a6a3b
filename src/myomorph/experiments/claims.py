"""The claims ledger: the paper's claims as a declarative table, checked against finished sweeps.

Each :class:`Claim` names a study spec, the metric (a ``result.json`` value or the last value of a
``metrics.csv`` column, per run), the runs it compares (cell filters) and how. :func:`evaluate`
computes, per group of runs, the IQM with its 95 % stratified bootstrap CI (strata: the task,
where the claim does not fix it; :data:`STRATA_AXES`) and the mean +- std, and a verdict from those
numbers only (lower is better unless ``higher_is_better``):

* ``less``: A beats B. reproduced if A's CI lies entirely on the better side of B's, not
  reproduced if entirely on the worse side, else "inconclusive (CIs overlap)";
* ``not_worse``: A is similar to or better than B. not reproduced only if A's CI lies entirely
  on B's worse side (overlapping CIs are "similar": reproduced);
* ``spread_less``: A varies less across ``across`` than B: per seed, the std of the metric over
  the axis's values is the score, compared as ``less``;
* ``worst``: A is the worst of A and the groups B: reproduced if A's CI lies on the worse side of
  every other group's, not reproduced if some group's lies on A's worse side, else inconclusive;
* ``best``: A is the best of A and the groups B: reproduced if A's CI lies on the better side of
  every other group's, not reproduced if some group's lies on A's better side, else inconclusive;
* ``below_zero``: in every group (A and each B) the metric is negative: reproduced if every CI
  lies below 0, not reproduced if some CI lies above 0, else inconclusive;
* ``at_most_zero``: in every group every run's metric is <= 0 (up to 1e-9 relative): a property
  that must hold run by run (e.g. MPC never worse than its plan), so one run above 0 refutes it;
* ``some_better``: some runs of A are better than every run of B (a claim about the best runs,
  not the typical one). k = the number of A runs better than B's best run; under the null that
  the A and B scores are exchangeable (one distribution, runs labelled at random), the chance
  that the k best of the pooled n_A + n_B runs are all A is C(n_A, k) / C(n_A + n_B, k)
  (:func:`top_runs_p`). reproduced if that is < 0.05, not reproduced if the same holds with A and
  B swapped (B's best runs beat every A run), else inconclusive. The test needs several runs: at
  8 seeds each, 4 A runs must beat every B run (p = 0.038; 3 give 0.10), and with at most 3
  seeds on each side no outcome reaches 0.05, so the verdict stays inconclusive.

Each run gives one number, its *score* (``Claim.score``):

* ``final`` (default): ``result.json[metric]`` if it is a number, else the last value of the
  ``metrics.csv`` column; a ``metric`` with ``/`` is a path into ``result.json``'s nested
  tables (``"robustness/chaotic 2.14 kg/return_mean"``: the return of the fixed-goal
  evaluation under that load); with ``minus`` (another such path, or a column) the score is
  the difference, e.g. the return lost under the load (``minus="robustness/none/return_mean"``);
* ``late_best``: the best value (max, or min when lower is better) of the ``metrics.csv`` column
  over the rows of the last ``late`` fraction of the run's steps (column ``step``; default the last
  tenth): how high the run got late in training, not only where it stopped;
* ``curve_mean``: the mean of the ``metrics.csv`` column over the run's steps (trapezoid area
  over column ``step``, divided by the step range): the area under the learning curve, the
  data-efficiency score of a run (higher for a run that learns earlier, at the same end);
* ``area``: ``result.json[metric]`` is a curve over ``result.json[over]`` (e.g. the relative
  return over the force levels): its trapezoid area divided by the x range, i.e. the curve's mean
  over the x interval (1 for a curve that stays at 1).

A claim's B groups may come from another sweep directory (``b_sweep``, a pattern in which
``{sweep}`` is A's sweep directory name and ``{suffix}`` its budget suffix, ``-medium`` or none),
e.g. a sweep generated from A's (the matched torque sweep of Suppl. Fig. 12,
:data:`myomorph.experiments.reproduce.FOLLOW_UPS`) or another spec's sweep at the same budget
(``"fig4_pd_oc{suffix}"``).

A group with fewer than 2 runs is "inconclusive (n = 1)"; a spread over a single axis value is
"inconclusive (budget: one <axis> value)". RL claims (``rl=True``) also need runs that learn the
task: unless every compared group has a run whose mean final hand-goal distance (a
``*distance*`` metrics column, m) is under ``solved_distance``, the verdict is
"inconclusive (budget)"; the row's note says which groups solved it and the updates each run
got (metrics column ``updates``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from myomorph.report.labels import value_text
from myomorph.report.load import load_sweep
from myomorph.report.rl_solve import SOLVED_DISTANCE
from myomorph.report.stats import iqm, stratified_bootstrap_ci
from myomorph.studies import hopping_fmax

KINDS = ("less", "not_worse", "spread_less", "worst", "best", "below_zero", "at_most_zero", "some_better")
SCORES = ("final", "late_best", "curve_mean", "area")
#: significance level of the ``some_better`` test (one-sided)
TOP_RUNS_ALPHA = 0.05


@dataclass(frozen=True)
class Claim:
    """One claim of the paper (module docstring): ``a`` against ``b`` in study ``spec``."""

    claim: str
    spec: str
    kind: str
    a: dict
    b: tuple[dict, ...]
    metric: str = "best_cost"
    where: dict = field(default_factory=dict)
    across: str | None = None
    higher_is_better: bool = False
    rl: bool = False
    solved_distance: float = SOLVED_DISTANCE
    score: str = "final"
    late: float = 0.1
    over: str | None = None
    b_sweep: str | None = None
    minus: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"claim {self.claim!r}: unknown kind {self.kind!r} (choose from {KINDS})")
        if self.kind == "spread_less" and not self.across:
            raise ValueError(f"claim {self.claim!r}: kind 'spread_less' needs 'across'")
        if self.score not in SCORES:
            raise ValueError(f"claim {self.claim!r}: unknown score {self.score!r} (choose from {SCORES})")
        if self.score == "area" and not self.over:
            raise ValueError(f"claim {self.claim!r}: score 'area' needs 'over' (the result key of the x values)")
        if self.minus is not None and self.score != "final":
            raise ValueError(f"claim {self.claim!r}: 'minus' needs score 'final', got {self.score!r}")
        if not 0.0 < self.late <= 1.0:
            raise ValueError(f"claim {self.claim!r}: late must be in (0, 1], got {self.late!r}")
        if self.b_sweep is not None and "{sweep}" not in self.b_sweep and "{suffix}" not in self.b_sweep:
            raise ValueError(
                f"claim {self.claim!r}: b_sweep must contain '{{sweep}}' or '{{suffix}}', got {self.b_sweep!r}"
            )


M, T = {"morphology": "muscle"}, {"morphology": "torque"}
SMOOTH, BALL = {"task": "ArmHillSmoothReach"}, {"task": "ArmHillBallHit"}
ABLATED = ("muscle", "muscle-no-fl", "muscle-const-r", "muscle-no-actdyn")  # the muscle variants
#: The physics steps of the time-step ablation (timestep_ablation's env_kwargs cells): ArmMuJoCo's
#: own 5 ms, and 1 ms with the frame skip that keeps the 0.01 s control step.
STEP_5MS, STEP_1MS = {"timestep": 0.005, "frame_skip": 2}, {"timestep": 0.001, "frame_skip": 10}
PD = {"morphology": "pd"}
#: An RL row on the final test return (higher is better; "solved" checked, ``rl=True``).
RL_RETURN = {"metric": "test_return_mean", "higher_is_better": True, "rl": True}
#: The actuators the muscle is compared with in the supplementary chaotic-load sweeps.
OTHER_ACTUATORS = (T, PD, {"morphology": "lowpass-fast"}, {"morphology": "lowpass-slow"})

#: The arm's claims (issue 9); the Biped and FullBody issues add theirs.
ARM_CLAIMS: tuple[Claim, ...] = (
    Claim(
        "MPC (ours, issue 9): on the nominal plant MPC is never worse than its warm-start plan "
        "(mpc_cost - open-loop cost <= 0, muscle and torque)",
        "fig7_mpc",
        "at_most_zero",
        M,
        (T,),
        metric="mpc_minus_open_loop",
        where={"load_mass": 0.0},
    ),
    Claim(
        "MPC (ours, issue 9): under the unknown 1 kg load MPC beats the plan run open loop "
        "(mpc_cost - open-loop cost < 0, muscle and torque)",
        "fig7_mpc",
        "below_zero",
        M,
        (T,),
        metric="mpc_minus_open_loop",
        where={"load_mass": 1.0},
    ),
    Claim(
        "Smooth reaching (OC): the muscle arm reaches a lower cost than the torque arm at c = 0.3 s",
        "fig3_oc",
        "less",
        M,
        (T,),
        where={**SMOOTH, "c": 0.3},
    ),
    Claim(
        "Smooth reaching (OC): the muscle arm's cost varies less across control resolutions c",
        "fig3_oc",
        "spread_less",
        M,
        (T,),
        where=SMOOTH,
        across="c",
    ),
    Claim(
        "Smooth reaching (OC): the muscle arm is robust to CMA-ES's sigma (varies less across sigma)",
        "fig5_sigma",
        "spread_less",
        M,
        (T,),
        where={"c": 0.3},
        across="sigma",
    ),
    Claim(
        "Smooth reaching (OC, c = 0.3 s): PD (learned gains) improves on torque",
        "fig4_pd_oc",
        "less",
        {"morphology": "pd-gains"},
        (T,),
    ),
    Claim(
        "Smooth reaching (OC, c = 0.3 s): PD does not improve on the muscle arm",
        "fig4_pd_oc",
        "not_worse",
        M,
        ({"morphology": "pd-gains"},),
    ),
    Claim(
        "Precise reaching (RL): the muscle arm is more data-efficient (higher test return at the end)",
        "fig3_rl_reaching",
        "less",
        M,
        (T,),
        where={"task": "ArmReachPrecise"},
        **RL_RETURN,
    ),
    Claim(
        "Precise reaching (RL): the muscle arm is more data-efficient (higher area under the test "
        "return's learning curve)",
        "fig3_rl_reaching",
        "less",
        M,
        (T,),
        where={"task": "ArmReachPrecise"},
        **RL_RETURN,
        score="curve_mean",
    ),
    Claim(
        "Fast reaching (RL): the torque arm is similar or better",
        "fig3_rl_reaching",
        "not_worse",
        T,
        (M,),
        where={"task": "ArmReachFast"},
        **RL_RETURN,
    ),
    Claim(
        "Ball serve (OC, c = 0.3 s): the torque arm is similar or better",
        "fig3_oc",
        "not_worse",
        T,
        (M,),
        where={**BALL, "c": 0.3},
    ),
    Claim(
        "MPC (nominal plant): muscle MPC's final cost varies less across t_pred than torque MPC's",
        "fig7_mpc",
        "spread_less",
        M,
        (T,),
        metric="mpc_cost",
        where={"load_mass": 0.0},
        across="t_pred",
    ),
    Claim(
        "MPC (unknown 1 kg load): muscle MPC's final cost varies less across t_pred",
        "fig7_mpc",
        "spread_less",
        M,
        (T,),
        metric="mpc_cost",
        where={"load_mass": 1.0},
        across="t_pred",
    ),
    Claim(
        "MPC under unknown loads 1-5 kg: muscle MPC's final cost varies less across the load",
        "fig13_mpc_loads",
        "spread_less",
        M,
        (T,),
        metric="mpc_cost",
        across="load_mass",
    ),
    # Fig. 8 reads the fixed-goal evaluation after training (result.json's "robustness" table,
    # 10 goals), not the training's own test episodes; the chaotic load is the released code's
    # 2.14 kg ball on a 0.6 m cable.
    Claim(
        "Robustness (RL): under the chaotic load (a 2.14 kg ball on a cable, unseen in training) "
        "the muscle policy's return is higher (10 fixed goals)",
        "fig8_robustness",
        "less",
        M,
        (T,),
        metric="robustness/chaotic 2.14 kg/return_mean",
        higher_is_better=True,
        rl=True,
    ),
    Claim(
        "Robustness (RL): the muscle policy loses less return than the torque policy under the "
        "chaotic load (return with the load minus without it, 10 fixed goals)",
        "fig8_robustness",
        "less",
        M,
        (T,),
        metric="robustness/chaotic 2.14 kg/return_mean",
        minus="robustness/none/return_mean",
        higher_is_better=True,
        rl=True,
    ),
    # Fig. 4 right: "PD-control does not yield an advantage over torque actuators with RL"; and,
    # for RL as for OC, "the muscle actuator outperforms all baselines".
    Claim(
        "PD (RL, Fig. 4 right): PD control brings no advantage over torque in precise reaching "
        "(torque's final test return similar or higher)",
        "fig4_pd_rl",
        "not_worse",
        T,
        (PD,),
        **RL_RETURN,
    ),
    Claim(
        "PD (RL, Fig. 4 right): the muscle arm outperforms torque and PD in precise reaching (final test return)",
        "fig4_pd_rl",
        "best",
        M,
        (T, PD),
        **RL_RETURN,
    ),
    # Suppl. Fig. 18 and 19: every actuator's policy under chaotic loads of several masses (a
    # ball on a 0.6 m cable, 10 fixed goals): "the muscle actuator is more robust for all
    # considered masses". The 60 N m sweep has no muscle (the muscle is not torque-limited):
    # its rows compare the muscle of the 30 N m sweep at the masses both sweeps evaluate.
    *(
        Claim(
            text,
            "actuators_30nm",
            "best",
            M,
            OTHER_ACTUATORS,
            metric=f"robustness/chaotic {mass} kg/return_mean",
            higher_is_better=True,
            rl=True,
            b_sweep=b_sweep,
        )
        for text, mass, b_sweep in (
            *(
                (
                    f"Chaotic loads (RL, Suppl. Fig. 18, tau_max 30 N m): with a {m} kg ball the muscle "
                    "policy's return is the highest of all actuators (10 fixed goals)",
                    m,
                    None,
                )
                for m in (0.5, 1.0, 1.5, 2.0)
            ),
            *(
                (
                    f"Chaotic loads (RL, Suppl. Fig. 19): with a {m} kg ball the muscle policy's return is "
                    "higher than every actuator's at tau_max 60 N m (10 fixed goals)",
                    m,
                    "actuators_60nm{suffix}",
                )
                for m in (1.0, 2.0)
            ),
        )
    ),
    Claim(
        "Torque limit (RL, Suppl. Fig. 17 vs 18): the torque arm learns worse with tau_max 60 N m "
        "than with 30 N m (final test return)",
        "actuators_30nm",
        "less",
        T,
        (T,),
        **RL_RETURN,
        b_sweep="actuators_60nm{suffix}",
    ),
    Claim(
        "Ablation (OC, c = 0.3 s): removing force-velocity hurts most",
        "fig11_ablations",
        "worst",
        {"morphology": "muscle-no-fv"},
        tuple({"morphology": m} for m in ABLATED),
        where={"c": 0.3},
    ),
    *(
        Claim(
            f"Jerk-weight sensitivity (ours): at w_jerk = {w:g} the muscle arm still beats the torque arm "
            "in smooth reaching (c = 0.3 s)",
            "jerk_weight",
            "less",
            M,
            (T,),
            where={"task_kwargs": {"w_jerk": w}},
        )
        for w in (1e-7, 1e-6, 1e-5)
    ),
    *(
        Claim(
            f"PD gain range (ours): with {text} (N m/rad, N m s/rad; {why}), PD "
            "(learned gains) improves on torque in smooth reaching (c = 0.3 s)",
            "pd_gain_ranges",
            "less",
            {"morphology_kwargs": {"kp_max": kp, "kd_max": kd}},
            (T,),
            b_sweep="fig4_pd_oc{suffix}",
        )
        for kp, kd, text, why in (
            (300.0, 50.0, "kp_max 300, kd_max 50", "both joints, the morphology's default"),
            (
                [300.0, 120.0],
                [34.0, 10.0],
                "kp_max 300/120, kd_max 34/10",
                "shoulder/elbow: twice the hand-tuned gains, ArmHill's default",
            ),
            (120.0, 10.0, "kp_max 120, kd_max 10", "both joints"),
        )
    ),
    # Suppl. Fig. 21: at the 1 ms physics step (the 0.01 s control step kept) the muscle arm
    # learns as at 5 ms and keeps its advantage, while the torque arm learns worse.
    Claim(
        "Time-step ablation (RL): at the 1 ms physics step the muscle arm keeps its advantage over torque",
        "timestep_ablation",
        "less",
        M,
        (T,),
        where={"env_kwargs": STEP_1MS},
        **RL_RETURN,
    ),
    Claim(
        "Time-step ablation (RL): the muscle arm learns as well at the 1 ms physics step as at 5 ms "
        "(final test return similar or higher)",
        "timestep_ablation",
        "not_worse",
        {**M, "env_kwargs": STEP_1MS},
        ({**M, "env_kwargs": STEP_5MS},),
        **RL_RETURN,
    ),
    Claim(
        "Time-step ablation (RL): the torque arm learns worse at the 1 ms physics step than at 5 ms",
        "timestep_ablation",
        "less",
        {**T, "env_kwargs": STEP_5MS},
        ({**T, "env_kwargs": STEP_1MS},),
        **RL_RETURN,
    ),
)


HOP, SQUAT, JUMP = {"task": "BipedHop"}, {"task": "FullBodySquat"}, {"task": "FullBodyJump"}

#: The Biped's hopping claims (issue 10). Hopping has no hand-goal distance, so "solved" is not
#: checked (no ``rl=True``): read them with the learning curves and the number of env steps the
#: runs got. Rows: data efficiency (final test return, IQM CIs); the best late torque runs against
#: every muscle run (``some_better`` on each run's best test return over the last tenth of
#: training); robustness to random forces (the mean relative return over the sigma grid,
#: ``forces.npz``'s curve as result.json's ``forces_relative``); and consistency across F_max (per
#: seed, the std of the final test return across the muscle sweep's F_max against the std across
#: the matched tau_max of the torque sweep generated from it: python -m
#: myomorph.studies.hopping_fmax, run by ``myomorph reproduce`` after the muscle sweep).
BIPED_CLAIMS: tuple[Claim, ...] = (
    Claim(
        "Hopping (RL): the muscle Biped learns to hop with fewer steps (higher final test return)",
        "fig3_rl_hopping",
        "less",
        M,
        (T,),
        metric="test_return_mean",
        higher_is_better=True,
    ),
    Claim(
        "Hopping (RL): the muscle Biped is more data-efficient (higher area under the test return's learning curve)",
        "fig3_rl_hopping",
        "less",
        M,
        (T,),
        metric="test_return_mean",
        higher_is_better=True,
        score="curve_mean",
    ),
    Claim(
        "Hopping (RL): some late torque runs reach a higher return than every muscle run (best test "
        "return over the last tenth of training)",
        "fig3_rl_hopping",
        "some_better",
        T,
        (M,),
        metric="test_return_mean",
        higher_is_better=True,
        score="late_best",
    ),
    Claim(
        "Random forces (RL, Fig. 10): the muscle Biped is more robust (higher mean return relative to "
        "the unperturbed one over the sigma grid)",
        "fig10_hopping_forces",
        "less",
        M,
        (T,),
        metric="forces_relative",
        higher_is_better=True,
        score="area",
        over="forces_sigmas",
    ),
    Claim(
        "F_max (RL, Suppl. Fig. 12): the muscle Biped's final return varies less across F_max than the "
        "torque Biped's across the matched tau_max",
        "fig12_hopping_fmax",
        "spread_less",
        {},
        ({},),
        metric="test_return_mean",
        across="env_kwargs",
        b_sweep=hopping_fmax.torque_sweep_name("{sweep}"),
    ),
)

#: The FullBody's claims (issue 11).
FULL_BODY_CLAIMS: tuple[Claim, ...] = (
    Claim(
        "Squat (OC, c = 0.3 s): the muscle body reaches a lower cost than the torque body",
        "fig3_oc_fullbody",
        "less",
        M,
        (T,),
        where={**SQUAT, "c": 0.3},
    ),
    Claim(
        "Squat (OC): the muscle body's cost varies less across control resolutions c",
        "fig3_oc_fullbody",
        "spread_less",
        M,
        (T,),
        where=SQUAT,
        across="c",
    ),
    Claim(
        "Jump (OC, c = 0.3 s): the torque body jumps at least as high",
        "fig3_oc_fullbody",
        "not_worse",
        T,
        (M,),
        where={**JUMP, "c": 0.3},
    ),
    Claim(
        "MPC squat: muscle MPC's final cost varies less across the unknown hip forces",
        "fig9_squat_mpc_force",
        "spread_less",
        M,
        (T,),
        metric="mpc_cost",
        across="hip_force",
    ),
)

#: Every claim ``myomorph reproduce`` checks.
CLAIMS: tuple[Claim, ...] = ARM_CLAIMS + BIPED_CLAIMS + FULL_BODY_CLAIMS


@dataclass
class Group:
    """The statistics of one group of runs (or of per-seed spreads)."""

    label: str
    scores: np.ndarray
    iqm: float = float("nan")
    ci: tuple[float, float] = (float("nan"), float("nan"))
    mean: float = float("nan")
    std: float = float("nan")

    @property
    def n(self) -> int:
        return int(len(self.scores))

    def text(self) -> str:
        if self.n == 0:
            return f"{self.label}: no runs"
        return (
            f"{self.label}: IQM {_num(self.iqm)} [{_num(self.ci[0])}, {_num(self.ci[1])}], "
            f"{_num(self.mean)} ± {_num(self.std)}, n = {self.n}"
        )


@dataclass
class ClaimResult:
    claim: Claim
    budget: str
    groups: list[Group]
    verdict: str
    note: str = ""


def _num(x: float) -> str:
    if not np.isfinite(x):
        return "nan"
    return f"{x:.4g}" if abs(x) < 1e5 else f"{x:.3e}"


def _matches(cell: dict, filt: dict) -> bool:
    return all(cell.get(k) == v for k, v in filt.items())


def _label(filt: dict) -> str:
    """A group's name: its filter's values (``value_text``: a table as key-value pairs)."""
    return ", ".join(value_text(v) for v in filt.values()) or "all"


def _final(run, metric: str) -> float | None:
    """A run's final ``metric``: a ``/`` path into ``result.json`` (None where it leads to no
    finite number), else :meth:`~myomorph.report.load.Run.final`."""
    if "/" not in metric:
        return run.final(metric)
    value: Any = run.result or {}
    for key in metric.split("/"):
        value = value.get(key) if isinstance(value, dict) else None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        return None
    return float(value)


def _trapezoid_mean(x: np.ndarray, y: np.ndarray) -> float | None:
    """The trapezoid area under ``y(x)`` (sorted by x) divided by the x range; None for fewer
    than two points or an empty range."""
    order = np.argsort(x)
    x, y = x[order], y[order]
    if len(x) < 2 or x[-1] <= x[0]:
        return None
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)) / (x[-1] - x[0]))


def run_score(run, claim: Claim) -> float | None:
    """One run's number for ``claim`` (its ``score``, module docstring); None when the run has
    none (the metric is missing or not finite)."""
    if claim.score == "final":
        value = _final(run, claim.metric)
        if claim.minus is None or value is None:
            return value
        base = _final(run, claim.minus)
        return None if base is None else value - base
    if claim.score == "late_best":
        values = run.column(claim.metric)
        if values is None:
            return None
        steps = run.column("step")
        if steps is None or len(steps) != len(values):
            steps = np.arange(1, len(values) + 1, dtype=float)  # no step column: rows
        ok = np.isfinite(values) & np.isfinite(steps)
        if not ok.any():
            return None
        values, steps = values[ok], steps[ok]
        late = values[steps >= (1.0 - claim.late) * steps.max()]
        return float(late.max() if claim.higher_is_better else late.min())
    if claim.score == "curve_mean":
        values, steps = run.column(claim.metric), run.column("step")
        if values is None or steps is None or len(steps) != len(values):
            return None
        ok = np.isfinite(values) & np.isfinite(steps)
        return _trapezoid_mean(steps[ok], values[ok])
    if claim.score == "area":
        result = run.result or {}
        y, x = result.get(claim.metric), result.get(claim.over)
        if not isinstance(y, list) or not isinstance(x, list) or len(x) != len(y) or len(x) < 2:
            return None
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            return None
        return _trapezoid_mean(x, y)
    raise ValueError(f"unknown score {claim.score!r} (choose from {SCORES})")


def top_runs(a: np.ndarray, b: np.ndarray, higher_is_better: bool = False) -> tuple[int, float]:
    """k, the number of ``a`` scores better than every ``b`` score, and p = C(n_a, k) / C(n_a +
    n_b, k): the chance that the k best of the pooled scores are all a's when the labels are
    exchangeable (p = 1 for k = 0)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not len(a) or not len(b):
        return 0, 1.0
    k = int(np.sum(a > b.max())) if higher_is_better else int(np.sum(a < b.min()))
    return k, top_runs_p(len(a), len(b), k)


def top_runs_p(n_a: int, n_b: int, k: int) -> float:
    """C(n_a, k) / C(n_a + n_b, k): under exchangeable labels, the chance that the k best of n_a +
    n_b runs are all from the group of n_a (:func:`top_runs`)."""
    from math import comb

    if not 0 <= k <= n_a:
        raise ValueError(f"top_runs_p: k must be in [0, n_a = {n_a}], got {k}")
    return comb(n_a, k) / comb(n_a + n_b, k)


def group_stats(label: str, strata: list[np.ndarray]) -> Group:
    """IQM, its 95 % stratified bootstrap CI, mean and std of the pooled strata."""
    strata = [np.asarray(s, dtype=float) for s in strata if len(s)]
    scores = np.concatenate(strata) if strata else np.zeros(0)
    g = Group(label, scores)
    if g.n:
        g.iqm = float(iqm(scores))
        lo, hi = stratified_bootstrap_ci(strata)
        g.ci = (float(lo), float(hi))
        g.mean, g.std = float(scores.mean()), float(scores.std())
    return g


def _better(a: Group, b: Group, higher: bool) -> bool:
    """a's CI entirely on the better side of b's."""
    return a.ci[0] > b.ci[1] if higher else a.ci[1] < b.ci[0]


def verdict(kind: str, a: Group, others: list[Group], higher_is_better: bool = False) -> str:
    """The verdict of a claim from its groups' statistics (module docstring)."""
    if kind == "at_most_zero":
        groups = [a, *others]
        if any(g.n == 0 for g in groups):
            return "inconclusive (n = 0)"
        ok = all(np.all(g.scores <= 1e-9 * np.maximum(1.0, np.abs(g.scores))) for g in groups)
        return "reproduced" if ok else "not reproduced"
    if min([a.n] + [o.n for o in others]) < 2:
        return f"inconclusive (n = {min([a.n] + [o.n for o in others])})"
    if kind == "some_better":
        b = others[0]
        _k, p_a = top_runs(a.scores, b.scores, higher_is_better)
        _k, p_b = top_runs(b.scores, a.scores, higher_is_better)
        if p_a < TOP_RUNS_ALPHA:
            return "reproduced"
        if p_b < TOP_RUNS_ALPHA:
            return "not reproduced"
        return "inconclusive (best runs could be chance)"
    if kind == "below_zero":
        groups = [a, *others]
        if all(g.ci[1] < 0 for g in groups):
            return "reproduced"
        if any(g.ci[0] > 0 for g in groups):
            return "not reproduced"
        return "inconclusive (CIs overlap 0)"
    if kind in ("less", "spread_less"):
        b = others[0]
        hb = higher_is_better and kind == "less"
        if _better(a, b, hb):
            return "reproduced"
        if _better(b, a, hb):
            return "not reproduced"
        return "inconclusive (CIs overlap)"
    if kind == "not_worse":
        return "not reproduced" if _better(others[0], a, higher_is_better) else "reproduced"
    if kind in ("worst", "best"):
        # "A is the worst" is "A is the best" with better and worse swapped
        higher = higher_is_better if kind == "best" else not higher_is_better
        if all(_better(a, o, higher) for o in others):
            return "reproduced"
        if any(_better(o, a, higher) for o in others):
            return "not reproduced"
        return "inconclusive (CIs overlap)"
    raise ValueError(f"unknown claim kind {kind!r}")


#: Grid axes that stratify the bootstrap when a claim does not fix them (tasks, as in rliable);
#: other unfixed axes (e.g. t_pred in a claim over both horizons) are pooled.
STRATA_AXES = ("task",)


def _strata_key(cell: dict, fixed: set[str]) -> str:
    return repr(sorted((k, repr(v)) for k, v in cell.items() if k in STRATA_AXES and k not in fixed))


def evaluate(claim: Claim, sweep_dir: Path, budget: str) -> ClaimResult:
    """Check one claim against the finished runs of its sweep directory (and, for a claim with
    ``b_sweep``, of the B groups' sweep directory next to it)."""
    sweep_dir = Path(sweep_dir)
    dirs = [sweep_dir]
    if claim.b_sweep:
        suffix = sweep_dir.name[len(claim.spec) :] if sweep_dir.name.startswith(claim.spec) else ""
        dirs.append(sweep_dir.parent / claim.b_sweep.format(sweep=sweep_dir.name, suffix=suffix))
    for d in dirs:
        if not (d / "sweep.json").exists():
            return ClaimResult(claim, budget, [], "not run", f"no sweep {d.name}")
    loaded = [[r for r in load_sweep(d).runs if r.status == "done" and _matches(r.cell, claim.where)] for d in dirs]
    if not any(loaded):  # a sweep started, none of its runs finished yet: nothing to judge
        return ClaimResult(claim, budget, [], "not run", f"no finished run in {', '.join(d.name for d in dirs)}")
    filters = [claim.a, *claim.b]
    sources = [(claim.a, loaded[0], dirs[0].name)] + [(f, loaded[-1], dirs[-1].name) for f in claim.b]
    fixed = set(claim.where) | {k for f in filters for k in f} | ({claim.across} if claim.across else set())
    groups, memberships = [], []
    for i, (filt, runs, sweep_name) in enumerate(sources):
        members = [r for r in runs if _matches(r.cell, filt)]
        memberships.append(members)
        label = _label(filt) if filt or not claim.b_sweep else sweep_name
        if claim.b_sweep and filt and i > 0:  # a B group of the other sweep: say which
            label = f"{label} ({sweep_name})"
        if claim.kind == "spread_less":
            values = sorted({repr(r.cell.get(claim.across)) for r in members})
            by_seed: dict[tuple, list[float]] = {}
            for r in members:
                v = run_score(r, claim)
                if v is not None:
                    by_seed.setdefault((r.seed, _strata_key(r.cell, fixed)), []).append(v)
            if len(values) < 2:
                return ClaimResult(
                    claim,
                    budget,
                    [],
                    f"inconclusive (budget: one {claim.across} value)",
                    f"{len(members)} runs in {sweep_name}",
                )
            strata: dict[str, list[float]] = {}
            for (_seed, key), vals in by_seed.items():
                if len(vals) == len(values):
                    strata.setdefault(key, []).append(float(np.std(vals)))
            groups.append(group_stats(f"{label} (std across {claim.across})", [np.array(v) for v in strata.values()]))
        else:
            strata = {}
            for r in members:
                v = run_score(r, claim)
                if v is not None:
                    strata.setdefault(_strata_key(r.cell, fixed), []).append(v)
            groups.append(group_stats(label, [np.array(v) for v in strata.values()]))
    note = ""
    if claim.kind == "some_better" and all(g.n for g in groups):
        a, b = groups[0], groups[1]
        k, p = top_runs(a.scores, b.scores, claim.higher_is_better)
        best = max if claim.higher_is_better else min
        note = (
            f"best {a.label} {_num(best(a.scores))} vs best {b.label} {_num(best(b.scores))}; "
            f"{k} of {a.n} {a.label} runs beat every {b.label} run, p = {p:.3g} under exchangeable labels"
        )
    if claim.rl:
        solved, updates = _rl_progress(memberships, claim.solved_distance)
        cm = f"{claim.solved_distance * 100:g} cm"
        note = f"solved (a run's final hand-goal distance < {cm}): " + ", ".join(
            f"{g.label} {'yes' if ok else 'no'}" for g, ok in zip(groups, solved, strict=True)
        )
        note += "; updates per run: " + (", ".join(str(u) for u in updates) or "none")
        if not all(solved) and all(g.n for g in groups):  # (an empty group: the verdict says n = 0)
            return ClaimResult(claim, budget, groups, "inconclusive (budget)", note)
    result = verdict(claim.kind, groups[0], groups[1:], claim.higher_is_better)
    return ClaimResult(claim, budget, groups, result, note)


def _rl_progress(memberships, solved_distance: float) -> tuple[list[bool], list[int]]:
    """Whether each compared group (its runs, from its own sweep) has a run that solved the
    task, and the runs' updates."""
    updates, solved = [], []
    for members in memberships:
        ok = False
        for r in members:
            col = r.column("updates")
            if col is not None and np.isfinite(col).any():
                updates.append(int(col[np.isfinite(col)][-1]))
            for name, values in r.metrics.items():
                if (
                    "distance" in name
                    and np.isfinite(values).any()
                    and values[np.isfinite(values)][-1] < solved_distance
                ):
                    ok = True
        solved.append(ok)
    return solved, updates


def _metric_text(claim: Claim) -> str:
    """The metric as the table names it: the score applied to the metric (module docstring)."""
    if claim.score == "late_best":
        return f"best {claim.metric} over the last {claim.late:.0%} of the steps"
    if claim.score == "area":
        return f"mean of {claim.metric} over {claim.over} (area / range)"
    if claim.score == "curve_mean":
        return f"mean of {claim.metric} over the steps (area under the learning curve / steps)"
    if claim.minus is not None:
        return f"{claim.metric} - {claim.minus}"
    return claim.metric


def claims_table(results: list[ClaimResult], link: Any = None) -> list[str]:
    """Markdown rows: claim | study (budget) | statistic | verdict. ``link(spec)`` gives a
    relative path to the study's report page (or None)."""
    lines = [
        "| claim | study (budget) | statistic (IQM [95 % stratified bootstrap CI], mean ± std, n) | verdict |",
        "|---|---|---|---|",
    ]
    for r in results:
        study = f"{r.claim.spec} ({r.budget})"
        if link and link(r.claim.spec):
            study = f"[{r.claim.spec}]({link(r.claim.spec)}) ({r.budget})"
        stat = "; ".join(g.text() for g in r.groups) or "—"
        if r.note:
            stat += f" ({r.note})"
        metric = _metric_text(r.claim) + (
            ", higher is better" if r.claim.higher_is_better and r.claim.kind != "spread_less" else ", lower is better"
        )
        lines.append(f"| {r.claim.claim} | {study} | {metric}: {stat} | {r.verdict} |")
    return lines


__all__ = [
    "ARM_CLAIMS",
    "BIPED_CLAIMS",
    "CLAIMS",
    "Claim",
    "FULL_BODY_CLAIMS",
    "ClaimResult",
    "Group",
    "KINDS",
    "SCORES",
    "claims_table",
    "evaluate",
    "group_stats",
    "run_score",
    "top_runs",
    "top_runs_p",
    "verdict",
]
