"""When does an RL run solve its reaching task? (issue 9: "show that MPO solves precise reaching")

A reaching run counts as solved at the first test epoch whose mean final hand-goal distance
(metrics column ``test_final_distance_mean``, m) is under a threshold (2 cm by default, the claims
ledger's ``solved_distance``). For each run of a sweep this prints that epoch's env steps,
updates and training wall time (metrics column ``time``, summed over resumes), and the run's last
epoch::

    myomorph rl-solve runs/rl_precise_solve-medium [--distance 0.02] [--at-bound]

Wall times are those of the machine that ran the sweep, under whatever else it ran. With
``--at-bound`` it also plays each run's last policy (:func:`myomorph.rl.play.evaluate`,
:data:`AT_BOUND_EPISODES` seeded episodes) and gives the share of its greedy action components
at a bound of the action box: a run that has not solved with a share near 100 % plays one
saturated command whatever the goal, stuck at a corner of its action box, which the distance
alone does not tell.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from myomorph.report.load import RunData, load_sweep

#: A reaching run is solved below this mean final hand-goal distance (m); the claims ledger's
#: default too (``Claim.solved_distance``).
SOLVED_DISTANCE = 0.02
#: The metrics column of the mean final hand-goal distance of the test episodes (m).
DISTANCE = "test_final_distance_mean"
#: Episodes each run's last policy plays for the ``at_bound`` column.
AT_BOUND_EPISODES = 5


@dataclass(frozen=True)
class Epoch:
    """One logged test epoch of a run: env steps, updates, training wall time (s), distance (m)."""

    step: int
    updates: int
    time: float
    distance: float


def _epochs(run: RunData) -> list[Epoch]:
    cols = [run.column(name) for name in ("step", "updates", "time", DISTANCE)]
    if any(c is None for c in cols):
        return []
    return [Epoch(int(s), int(u), float(t), float(d)) for s, u, t, d in zip(*cols) if np.isfinite(d) and np.isfinite(u)]


def first_solved(run: RunData, distance: float = SOLVED_DISTANCE) -> Epoch | None:
    """The first test epoch of ``run`` whose mean final distance is under ``distance`` (or None)."""
    if distance <= 0:
        raise ValueError(f"distance must be positive (m), got {distance!r}")
    return next((e for e in _epochs(run) if e.distance < distance), None)


def _at_bound(run: RunData) -> str:
    """The share of the last policy's greedy action components at a bound, or "-" without one."""
    from myomorph.rl.play import evaluate
    from myomorph.rl.policy_file import POLICY

    if not (run.dir / POLICY).is_file():
        return "-"
    return f"{100 * evaluate(run.dir, episodes=AT_BOUND_EPISODES, seed=0)['at_bound']:.1f} %"


def solve_table(sweep_dir: str | Path, distance: float = SOLVED_DISTANCE, at_bound: bool = False) -> list[str]:
    """Markdown rows, one per run of the sweep: when it first solved the task, and its last
    epoch; with ``at_bound``, also the share of its last policy's actions at a bound (module
    docstring; this plays the policies, the rest only reads the logs)."""
    sweep = load_sweep(Path(sweep_dir))
    head = f"| run | status | first epoch under {distance * 100:g} cm: steps, updates, wall time | last epoch: steps, updates, distance |"
    rule = "|---|---|---|---|"
    if at_bound:
        head += f" last policy's actions at a bound ({AT_BOUND_EPISODES} episodes) |"
        rule += "---|"
    lines = [head, rule]
    for run in sweep.runs:
        epochs = _epochs(run)
        last = epochs[-1] if epochs else None
        hit = first_solved(run, distance)
        first = f"{hit.step:,}, {hit.updates:,}, {hit.time / 60:.1f} min" if hit else "not solved"
        end = f"{last.step:,}, {last.updates:,}, {last.distance * 100:.2f} cm" if last else "no test epochs"
        row = f"| {run.run_id} | {run.status} | {first} | {end} |"
        lines.append(row + (f" {_at_bound(run)} |" if at_bound else ""))
    return lines
