"""Speed of open-loop optimal control: one full CMA-ES run on the Hill arm and on the torque arm.

    python benchmarks/oc_speed.py [--generations 100] [--workers 2] [--repeats 1] [--before]
    python benchmarks/oc_speed.py --kernel

``--kernel`` times the Hill kernel alone instead (``hill_kernels.step_kernel``, one thread, CPU
time): on the muscle states met along 12 CMA-like rollouts (recorded at every 20th physics
step: the inputs of the kernel's call there) and on one of them repeated, in microseconds per
simulation and physics step.

For each morphology on ArmHill smooth point-reaching (0.9 s, c = 0.3 s, population 36): the wall
time of the CMA-ES run with the batched simulator myomorph picks (``make_simulator``:
``mujoco.rollout`` over threads for the torque arm; for the Hill muscle its compiled batch loop
over threads, :class:`~myomorph.envs.hill_batch.ThreadedHillBatch`), its rollouts/s and physics
steps/s, and the rollouts/s of the naive sequential loop (``env.step``, one rollout after
another) measured on one generation in the same run, with the speed-up. ``--before`` adds the
Hill arm's previous simulator (the Python loop of ``HillBatch`` in a process pool) as a third
run. The runs go generation by generation in turn (``cmaes.step`` on each one's own state, the
same results as ``cmaes.optimize``), so that load on a shared machine hits them alike; a run's
wall time is the sum of its generations'. ``--repeats N`` runs the whole comparison N times from
the same seed (the same best costs each time, checked) and reports the median wall times, with
each repeat's times and muscle / torque ratio, since one run on a shared machine moves by 15 % or
more. ``cpu [s]`` is the process's CPU time over a run's generations (all threads) and
``cpu/wall`` its parallelism (at most the cores): a muscle / torque ratio of wall times above the
ratio of CPU times means the Hill arm's threads use the cores less well, not that it computes
more. ``torque (tendons)`` is the torque arm built with the body's six tendons, which the torque
env leaves out since it does not use them (``models.base.drop_inert_tendons``; the same motion
bit for bit): the Hill arm against the very MuJoCo work it shares with the torque arm, the
yardstick of the issue-13 ratio. Targets (issue 4, issue 13): the Hill arm's full run under 30 s
on a 2-core machine, at most 1.5x the torque run (measured, before the torque env dropped its
tendons, as ``muscle / torque (tendons)`` now is).

Measured (issue 13) on the shared 2-core machine while the lead's study processes ran (load
average 6.3-7.2, so both cores were busy with other work: absolute times are about twice a quiet
machine's), ``python benchmarks/oc_speed.py --before``::

    morphology        wall [s]  rollouts/s  physics steps/s  naive rollouts/s  speed-up  best cost  vs torque
    muscle                60.7        59.3            53346              22.8      2.60     142.45       1.54
    muscle (before)       69.1        52.1            46860              22.4      2.33     142.45       1.75
    torque                39.4        91.3            82134              35.3      2.58     171.38       1.00

The same best costs: the runs are bit-identical. New / before = 0.88 (1.14x faster); muscle /
torque 1.54x (1.75x before). Earlier runs of the same command, as the compiled loop grew: only
the physics steps of a control step compiled, 69.2 s vs 73.4 s before (0.94), torque 37.8 s; the
whole ``simulate`` compiled, 62.6 s vs 69.1 s (0.91), torque 38.4 s. From the earlier session's
quiet-machine 36 s, the new simulator extrapolates to about 32 s (36 x 0.88): the < 30 s target
is not shown, nor muscle <= 1.5x torque (1.54x here).

Where a Hill physics step goes (one thread, per simulation and 1 ms physics step, loaded
machine): MuJoCo's position stage 2.8 us, of which tendon wrapping (``mj_tendon``, 6 spatial
tendons over 22 wraps) 1.5 us, four times per step (``mj_fwdPosition`` and RK4's three
intermediate stages: ``mj_RungeKutta`` 11.4 us); the Hill kernel 4.4 us (6 muscles x 3 RK4
substeps x 4 stages); the Python loop around MuJoCo's calls took 10-15 % before the compiled
loop. By instruction counts (valgrind, one 18-rollout chunk): 192k per simulation step for the
Hill arm (MuJoCo 117k, the numba kernel and libm about 50k, Python and bindings about 20k)
against 148k for the torque arm's ``mujoco.rollout`` (MuJoCo 123k: the torque model carries the
same tendons). The smooth-reaching model has no ball (``nbody`` 3) and no contacts (collision
detection off), and its sensors are computed once per control step; what is left per physics
step is the physics of the tendon-driven arm and the muscle ODE, which a bit-identical change
cannot skip. With CPU time instead of wall time (``time.process_time``, 36 rollouts of
CMA-like controls), the muscle batch costs 1.32x the torque batch on one core.

Issue 13, part 3 (the < 30 s target), profiled with CPU time on the loaded 2-core machine (load
average 4-6: absolute times are inflated and noisy, so only ratios taken within one process
count; perf sampling of a running batch; valgrind was not needed). Where a generation went:

* outside the simulator, per generation: ``ask`` 1.0 ms, ``param.controls`` 0.2 ms, the
  episode cost 0.4 ms, ``tell`` 0.9 ms, against about 600 ms of simulation CPU: < 1 %;
* ThreadedHillBatch's threads were balanced (per-thread CPU within 1-2 %) and blocked only
  about 1 % of the wall time (``/proc/self/task/*/schedstat``); each chunk's Python before the
  compiled loop, which holds the GIL, took 4.8 ms, 2 ms of it the env reset's static
  equilibrium bisection;
* inside the compiled loop, per physics step (perf): MuJoCo's profiling timers, which the
  bindings of MuJoCo 4 switch on with a clock of their own (``mjcb_time``; 6 % of samples in
  ``clock_gettime`` alone); 13 % in numba's ``NRT_incref`` / ``NRT_decref``, atomic reference
  counts of the arrays passed into the inlined muscle point function (four per point, 73
  points per simulation and step, each also a barrier to the processor's overlap of
  independent muscles); tendon wrapping (``mju_wrap``, ``atan2``, ``mj_tendon``) about 28 % of
  the samples now, MuJoCo's own physics of the model, which the torque arm pays alike.

Changes, all bit-identical (tests compare against the env loop and a second implementation of
the kernel; a fixed 6-generation CMA-ES run of both arms gave identical trajectories, costs and
CMA-ES histories before and after): the batch simulators run with MuJoCo's timers off
(``myomorph.envs.mujoco_lib.timers_off``; torque too, since ``NativeBatch`` does the same); the
Hill kernel runs stage by stage over the batch with its parameters as tuples (no reference
counts; ``hill_kernels.step_kernel``: 4.2 -> 2.9 us per simulation and physics step); the env
remembers the static equilibrium of a posture it saw (the reset inside each chunk: 2.1 -> 0.05
ms); ThreadedHillBatch takes chunks 12, 12, 6, 6 from a queue, so a thread slowed by another
process no longer holds up the generation. Timers off alone: 0.878x the muscle batch's CPU
time, 0.838x the torque's (interleaved A/B in one process).

Before and after in one process (main's code imported under another package name, the same
36 CMA-like control sequences, min over repeats; ``time.thread_time``, one thread)::

    before == after: bit-identical trajectories
    muscle: before 575.0 ms, after 461.5 ms CPU per 36 rollouts (min of 8); 17.75 -> 14.24 us per physics step; after/before 0.803
    torque: before 450.7 ms, after 379.1 ms CPU per 36 rollouts (min of 8); 13.91 -> 11.70 us per physics step; after/before 0.841
    muscle/torque CPU: before 1.276, after 1.217

and with 2 threads (``time.process_time``): muscle 0.801x, torque 0.852x, muscle/torque 1.303
-> 1.226. ``python benchmarks/oc_speed.py --generations 20``, main's code then this code, one
invocation each, back to back (load average 5.3 and 5.8)::

    morphology        wall [s]  rollouts/s  physics steps/s  naive rollouts/s  speed-up  best cost  vs torque
    muscle                19.5        36.9            33225              13.4      2.75     146.32       1.36
    torque                14.3        50.2            45190              23.0      2.18     187.57       1.00

    morphology        wall [s]  rollouts/s  physics steps/s  naive rollouts/s  speed-up  best cost  vs torque
    muscle                13.9        51.7            46508              17.8      2.90     146.32       1.37
    torque                10.1        71.0            63930              18.5      3.83     187.57       1.00

Wall times under this load say little (0.71x both); by the CPU ratios, the lead's quiet 34.4 s
becomes about 27.5 s (0.80x) and the torque run's 23.5 s about 20 s: the < 30 s target and
muscle <= 1.5x torque, still to be shown on a quiet machine.

The lead's checks on the nearly quiet machine (load average 1.6-2.4 left over from stopped
studies), issue 13. Before the changes, at 418c8f6, ``--before``: muscle 34.4 s, torque 23.5 s,
1.46x. After them, ``--before``: muscle 33.7 s, muscle (before) 40.6 s, torque 23.2 s, 1.45x;
without ``--before``: muscle 32.8 s, torque 23.2 s, 1.42x, best costs 142.45 / 171.38. The old
and new code at ``--generations 30``, back to back twice (``PYTHONPATH`` to each tree): muscle
10.0 / 7.7 s and 9.9 / 8.9 s (0.77x, 0.90x), torque 6.9 / 5.7 s and 7.0 / 6.4 s. So the A/B
shows the gain, but the full 100-generation run did not fall under 30 s here: muscle <= 1.5x
torque is met, and < 30 s is still not shown.

The next session, the same code (at 3721d77 and after), ``python benchmarks/oc_speed.py`` on the
quiet machine (first at the session's start, load average 0.8; then three times with the
background RL study paused by SIGSTOP, load average from the paused processes only):

    muscle 31.1 s, torque 21.4 s, 1.45x  (session start)
    muscle 28.7 s, torque 20.3 s, 1.42x
    muscle 26.0 s, torque 18.5 s, 1.40x
    muscle 27.1 s, torque 19.1 s, 1.42x

Best costs 142.45 / 171.38 in every run. Three of four runs are under 30 s, and every one is at
most 1.5x torque; the machine's own speed moves by about 15 % between runs (the torque run
alone: 18.5-21.4 s), which is the spread of the muscle runs too.

A later session (no OC code changed since), once, right after its RL study stopped (load average
0.8): muscle 42.0 s, torque 26.2 s, 1.60x, best costs 142.45 / 171.38. The torque run alone was
1.2-1.4x slower than in the runs above, so the machine was; but the muscle run lost more (1.60x
against 1.40-1.45x), and neither target held in that run.

The session after (no OC code changed), right after its RL queues stopped (load average 0.8),
``python benchmarks/oc_speed.py --repeats 3``: muscle 35.0 / 38.5 / 31.8 s, torque 21.4 / 23.8 /
19.5 s, muscle / torque 1.64, 1.62, 1.63 (medians 35.0 s, 21.4 s, 1.63x; best costs 142.45 /
171.38 in each). Neither target held. Then, to see whether the code or the machine moved, the
code at 3721d77 (where 1.40-1.45x was measured) against today's, alternately,
``--generations 30``: old muscle 9.1 / 9.7 s, torque 5.4 / 5.9 s (1.69x, 1.66x); new muscle 8.1 /
8.6 s, torque 5.3 / 5.4 s (1.52x, 1.61x). Today's code is the faster one; the machine gives the
Hill arm a larger share than it did (the same code, 1.42x then, 1.66-1.69x now).

The session after (issue 13, part 3). On this machine the batched Hill kernel took 8.2-9.9 us
per simulation and physics step (a (12, 6) batch, CPU time, loaded machine), 31 % of a muscle
rollout's perf samples, against the 2.9 us quoted above. Its assembly showed why: LLVM had left
``fast._activation`` and ``fast._branch_v`` as calls, and each call stored the 21 muscle
parameters (a tuple) and the caller's live values on the stack. Numba now inlines both
(``inline="always"``, the same arithmetic): 5.8-6.9 us (0.72x), a muscle rollout 0.94x its CPU
time, bit-identical (the batch tests; a fixed 6-generation CMA-ES run gives the same best cost,
182.69590087786634, and the same best x). Right after the RL queues stopped (load average
1.5-1.8 with the benchmark's own threads), ``python benchmarks/oc_speed.py``, the previous code
(8cae007) and this code alternately::

    8cae007   muscle 45.4 s, torque 28.4 s, 1.60x
    this      muscle 40.6 s, torque 26.0 s, 1.56x
    8cae007   muscle 40.6 s, torque 24.8 s, 1.64x
    this      muscle 35.9 s, torque 22.7 s, 1.58x

Best costs 142.45 / 171.38 in each. The ratio moves from 1.60-1.64x to 1.56-1.58x; neither
target holds on this machine (the torque run alone takes 22.7-28.4 s, against 18.5-21.4 s when
the 1.40-1.45x runs above were measured).

The next session (no simulation code changed; the CPU-time columns added), with the RL queues
paused by SIGSTOP (load average 2.1-2.8, decaying from the paused work),
``python benchmarks/oc_speed.py --repeats 2``::

    repeat 1: muscle 23.0 s, torque 14.5 s; muscle / torque 1.58
    repeat 2: muscle 24.3 s, torque 15.3 s; muscle / torque 1.59
    morphology   wall [s]  cpu [s]  cpu/wall  best cost  vs torque  cpu vs torque
    muscle           23.6     45.1      1.91     142.45       1.58           1.56
    torque           14.9     28.9      1.93     171.38       1.00           1.00

The machine was fast that day (the torque run 14.9 s): the Hill arm's run is under 30 s, but
1.58x the torque run. Both use the two cores alike (cpu/wall 1.91 and 1.93), so the ratio is
computation, not threading: 1.56x the CPU time, about 5 us more per simulation and physics step
than the torque arm's 8.9 us, which is the Hill kernel's share (5.8-6.9 us measured above, on a
loaded machine). Every exponent of the standard set (FL 1.5 and 3, PEE 2.5, SEE 0.0425 / 0.017
= 2.5 exactly, Hatze 3) already takes the multiplication path of ``fast._pow``.

The session after (no simulation code changed), with the RL queues paused by SIGSTOP (load
average 1.8-2.0), ``python benchmarks/oc_speed.py --repeats 3``::

    repeat 1: muscle 20.6 s, torque 13.3 s; muscle / torque 1.55
    repeat 2: muscle 19.0 s, torque 12.3 s; muscle / torque 1.55
    repeat 3: muscle 17.4 s, torque 11.2 s; muscle / torque 1.55
    morphology   wall [s]  cpu [s]  cpu/wall  best cost  vs torque  cpu vs torque
    muscle           19.0     37.3      1.96     142.45       1.55           1.56
    torque           12.3     23.9      1.95     171.38       1.00           1.00

The machine's speed moved by 18 % over the three repeats, the ratio not at all: within one
invocation it is a steady measure (``--generations 40 --repeats 2``: 1.53-1.55 in every run of
that day), which the A/B tests below use. The Hill arm's run is well under 30 s; muscle <= 1.5x
torque would need the muscle run 3 % faster, about a tenth of the kernel's share. Where the
kernel stands (``--kernel``, one thread, CPU time): 3.16 us per simulation and physics step on
states recorded along CMA-like rollouts (2.89 us on one state repeated), about a third of a Hill
rollout's perf samples, against the muscle arm's MuJoCo work at 0.8-0.9x the torque arm's
(its sensors run once per control step, the torque arm's in every physics step). Per physics
step the kernel evaluates 72 muscle points (6 muscles x 3 RK4 substeps x 4 stages) of about
10 divisions, one ``exp`` and one or two square roots each. Tried and measured, none kept:

* bit-identical: the concentric root skipped where the signs of the quadratic's coefficients
  already say it is > 0 (49 % of muscle points are lengthening), the eccentric branch then
  solved directly (the same bits: tested against the env loop and ``muscles.step``; 36 rollouts of
  90 control steps equal bit for bit): 0.87-0.93x the kernel's time on recorded states, but no
  gain in the simulation (``oc_speed --generations 40 --repeats 2``, alternately: 1.54 / 1.55
  against this code's 1.54 / 1.54); numba's ``error_model="numpy"`` (no zero-divisor checks):
  no change; ``OPENBLAS_NUM_THREADS=1`` (OpenBLAS's threads take 2-4 % of the samples): 1.54 /
  1.53 against 1.55 / 1.54, within the spread;
* upper bounds of changes that alter the numbers, on recorded states: every division by a
  parameter or a constant made a multiplication, 0.91-0.93x the kernel (about 3 % of a Hill
  rollout); ``exp`` removed outright, 0.83x (about 5 %). A real fast ``exp`` and reciprocals
  would together reach about 1.47-1.50x, and each changes the round-off of every Hill run,
  so the ArmHill runs of the committed ledger would no longer be reproduced bit for bit by
  the code; numba's ``fastmath={"arcp", "contract"}`` on the kernel made every rollout of the
  benchmark diverge at once (best cost 1e6). These were not adopted: the committed results
  reproducing exactly is worth more than the last 3 %.

What the profile did show: a third of the torque arm's CPU time was the paths of tendons it does
not use (``mju_wrap``, ``atan2``, ``mj_tendon``: 32 % of its perf samples). The joint-actuated
morphologies now build their model without them (``Morphology.reads_tendons``;
``tests/test_inert_tendons.py`` checks the motion bit for bit). The same session, RL queues
paused (load average 2.2-2.4), ``python benchmarks/oc_speed.py --repeats 2``::

    repeat 1: muscle 19.2 s, torque 5.6 s, torque (tendons) 12.4 s; muscle / torque 3.45
    repeat 2: muscle 19.6 s, torque 5.6 s, torque (tendons) 12.7 s; muscle / torque 3.48
    morphology        wall [s]  cpu [s]  cpu/wall  best cost  vs torque  cpu vs torque
    muscle                19.4     38.0      1.96     142.45       3.47           3.57
    torque                 5.6     10.7      1.90     171.38       1.00           1.00
    torque (tendons)      12.5     24.3      1.94     171.38       2.23           2.28
    muscle / torque (tendons): wall 1.55, cpu 1.56

The torque arm's run is 2.23x faster with the same best cost; the Hill arm against its own body's
MuJoCo work stays at 1.55x, and against the ideal torque motor, the choice a user weighs, it
costs 3.5x. (``benchmarks/fullbody_speed.py --generations 3 --rounds 2``, the code before and
after, back to back: the torque FullBody 38.4 -> 62.2 rollouts/s, best cost 509.05 both, muscle /
torque 1.26x -> 1.80x, within that benchmark's 3x target.)
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import time

import mujoco
import numpy as np

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop, ProcessPoolBatch
from myomorph.envs.hill_batch import HillBatch
from myomorph.morphologies import hill_kernels as hk
from myomorph.morphologies.torque import Torque
from myomorph.optim import cmaes
from myomorph.optim.config import OCConfig
from myomorph.optim.problem import ControlProblem


@contextlib.contextmanager
def tendons_kept():
    """Torque envs built with the body's tendons, as before ``drop_inert_tendons`` (the Hill
    arm's own body: its overhead against the same MuJoCo work)."""
    Torque.reads_tendons = True
    try:
        yield
    finally:
        del Torque.reads_tendons  # back to _JointMotors' False


def run_once(problems: dict, args: argparse.Namespace) -> tuple[dict, dict]:
    """One CMA-ES run per morphology from seed 1, generation by generation in turn; the states
    and each run's CPU time (the process's, all threads, summed over its generations)."""
    states = {
        name: cmaes.start(p.dim, OCConfig.x0, OCConfig.sigma, args.popsize, seed=1) for name, p in problems.items()
    }
    cpu = dict.fromkeys(problems, 0.0)
    for _ in range(args.generations):
        for name, problem in problems.items():
            start = time.process_time()
            cmaes.step(states[name], problem)
            cpu[name] += time.process_time() - start
    return states, cpu


def kernel_speed(rollouts: int = 12, every: int = 20, passes: int = 40) -> None:
    """Time ``step_kernel`` on the inputs it met along CMA-like rollouts (see the docstring)."""
    problem = ControlProblem({"task": "ArmHillSmoothReach", "morphology": "muscle"}, duration=0.9, c=0.3, workers=1)
    x = np.clip(OCConfig.x0 + OCConfig.sigma * np.random.default_rng(0).standard_normal((rollouts, problem.dim)), 0, 1)
    env = problem.env.unwrapped
    morph = env.morphology
    snapshots, calls = [], [0]

    class Recording(hk.HillBatchKernel):
        def forces(self) -> None:  # after it, S[cur] and W[0:3] still hold the call's inputs
            super().forces()
            calls[0] += 1
            if calls[0] % every == 0:
                snapshots.append((self._S.copy(), self._W.copy(), self._cur))

    morph.batch_kernel = lambda datas: Recording(morph, datas)  # this benchmark's env only
    HillBatch(env, seed=0, compiled=False).simulate(problem.param.controls(x))
    problem.close()
    cfg = Recording(morph, [env.data])._cfg

    def per_step(states) -> float:
        best = np.inf
        for _ in range(5):
            start = time.thread_time()
            for _ in range(passes):
                for S, W, cur in states:
                    hk.step_kernel(S, W, cur, *cfg)
            best = min(best, time.thread_time() - start)
        return best / (passes * len(states) * rollouts) * 1e6

    per_step(snapshots[:2])  # compiled (or loaded from numba's cache) before timing
    print(
        f"Hill kernel, ({rollouts}, {len(morph.muscle_names)}) batch, {morph.n_substeps} RK4 substeps per physics "
        f"step, {len(snapshots)} recorded states; CPU time, min of 5:"
    )
    print(f"  recorded states:       {per_step(snapshots):.2f} us per simulation and physics step")
    print(f"  one state, repeated:   {per_step(snapshots[:1] * len(snapshots)):.2f} us per simulation and physics step")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--popsize", type=int, default=36)
    parser.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    parser.add_argument("--repeats", type=int, default=1, help="whole runs of every arm; medians reported")
    parser.add_argument("--before", action="store_true", help="also run the previous Hill simulator")
    parser.add_argument("--kernel", action="store_true", help="time the Hill kernel alone on recorded states")
    args = parser.parse_args()
    if args.kernel:
        kernel_speed()
        return
    if args.repeats < 1 or args.generations < 1:
        parser.error("--repeats and --generations must be at least 1")
    print(
        f"oc_speed: ArmHillSmoothReach, {args.popsize} x {args.generations}, 0.9 s, c = 0.3 s; "
        f"mujoco {mujoco.__version__}, {platform.machine()}; load average {os.getloadavg()[0]:.1f} "
        f"on {os.cpu_count()} cores"
    )
    runs = {"muscle": "muscle", "torque": "torque", "torque (tendons)": "torque"}
    if args.before:
        runs = {"muscle": "muscle", "muscle (before)": "muscle", **runs}
    problems = {}
    for name, morph in runs.items():
        env_args = {"task": "ArmHillSmoothReach", "morphology": morph}
        with tendons_kept() if name == "torque (tendons)" else contextlib.nullcontext():
            problems[name] = ControlProblem(env_args, duration=0.9, c=0.3, workers=args.workers)
        if name == "muscle (before)":
            problems[name].close()
            problems[name].simulator = ProcessPoolBatch(env_args, problems[name].seed, args.workers, compiled=False)
        problems[name].simulator.simulate(problems[name].param.controls(np.full((2, problems[name].dim), 0.5)))
    walls: dict[str, list[float]] = {name: [] for name in runs}
    cpus: dict[str, list[float]] = {name: [] for name in runs}
    for repeat in range(args.repeats):
        states, cpu = run_once(problems, args)
        for name, state in states.items():
            walls[name].append(state.wall_time)
            cpus[name].append(cpu[name])
        if args.repeats > 1:
            print(
                f"repeat {repeat + 1}: "
                + ", ".join(f"{name} {state.wall_time:.1f} s" for name, state in states.items())
                + f"; muscle / torque {states['muscle'].wall_time / states['torque'].wall_time:.2f}"
                + f"; load average {os.getloadavg()[0]:.1f}"
            )
        if repeat == 0:
            first = {name: state.best_cost for name, state in states.items()}
        elif any(state.best_cost != first[name] for name, state in states.items()):
            raise SystemExit(f"repeat {repeat + 1} found other best costs than repeat 1: not deterministic")
    median = {name: float(np.median(times)) for name, times in walls.items()}
    median_cpu = {name: float(np.median(times)) for name, times in cpus.items()}
    print(
        f"{'morphology':16s} {'wall [s]':>9s} {'cpu [s]':>8s} {'cpu/wall':>8s} {'rollouts/s':>11s} "
        f"{'physics steps/s':>16s} {'naive rollouts/s':>17s} {'speed-up':>9s} {'best cost':>10s} "
        f"{'vs torque':>10s} {'cpu vs torque':>14s}"
    )
    for name, state in states.items():
        problem = problems[name]
        steps_per_rollout = problem.param.steps * problem.env.frame_skip
        rate = state.evaluations / median[name]
        with tendons_kept() if name == "torque (tendons)" else contextlib.nullcontext():
            naive = EnvLoop(make_env(**problem.env_args), seed=0)
        x = np.random.default_rng(0).uniform(0, 1, size=(args.popsize, problem.dim))
        start = time.perf_counter()
        naive.simulate(problem.param.controls(x))
        naive_rate = args.popsize / (time.perf_counter() - start)
        problem.close()
        print(
            f"{name:16s} {median[name]:9.1f} {median_cpu[name]:8.1f} {median_cpu[name] / median[name]:8.2f} "
            f"{rate:11.1f} {rate * steps_per_rollout:16.0f} {naive_rate:17.1f} {rate / naive_rate:9.2f} "
            f"{state.best_cost:10.2f} {median[name] / median['torque']:10.2f} "
            f"{median_cpu[name] / median_cpu['torque']:14.2f}"
        )
    if args.repeats > 1:
        ratios = [m / t for m, t in zip(walls["muscle"], walls["torque"])]
        print(
            f"wall times are medians of {args.repeats} repeats (the same best costs in each); muscle / torque "
            f"per repeat: {', '.join(f'{r:.2f}' for r in ratios)}, median {float(np.median(ratios)):.2f}"
        )
    print(
        f"muscle / torque (tendons), the Hill arm against the torque arm with its tendons: wall "
        f"{median['muscle'] / median['torque (tendons)']:.2f}, cpu {median_cpu['muscle'] / median_cpu['torque (tendons)']:.2f}"
    )


if __name__ == "__main__":
    main()
