"""Physics steps per second of the Hill-muscle arm against the torque arm, in one run.

    python benchmarks/hill_speed.py [--steps 90] [--batch 36] [--rounds 5] [--integrator euler]
                                    [--body arm_hill]

Body: the Hill test arm (``myomorph.morphologies.hill.hill_test_arm``: six wrapped spatial
tendons, 1 ms RK4 physics step, 10 physics steps per control step). Timed, each over the same
``--steps`` control steps of random stimulations / torques:

* ``hill env``: one simulation through ``MorphologyEnv.step`` (muscle state in Python);
* ``hill batch``: ``--batch`` simulations through :class:`~myomorph.envs.hill_batch.HillBatch`;
* ``torque rollout``: the same body with the ``torque`` morphology (``tau_max`` ArmHill's),
  ``--batch`` rollouts through ``mujoco.rollout`` on one thread (the baseline), with the body's
  tendons (which the torque env leaves out, ``Morphology.reads_tendons``: the Hill arm's own
  MuJoCo work), and on all cores for reference.

Rounds interleave the runs so machine noise hits them alike; the median rate over rounds is
reported (physics steps per second summed over the simulations of a run), with the ratio to the
one-thread torque rollout. Target: hill batch >= 0.3x torque rollout. ``--integrator`` overrides
MuJoCo's integrator of both bodies (e.g. ``euler``: the batch then steps with mj_step1/mj_step2);
``--body arm_hill`` times ArmHill (``models/arm_hill.py``, RK4 in its MJCF, smooth-reaching task
without the ball) instead of the test arm.

Measured 2026-12-21 (issue 13; the RL queues paused, load average about 2; the benchmark had
been broken since the torque morphology's ``tau_max`` became required), ``--rounds 3`` and
``--rounds 3 --body arm_hill``, physics steps/s::

    run                           test arm   vs torque      ArmHill   vs torque
    hill env (1 simulation)          27250       0.233        19978       0.152
    hill batch (36)                  74610       0.637        77918       0.592
    torque rollout, 1 thread        117199       1.000       131522       1.000
      with the tendons, 1 thread     74974       0.640        86993       0.661
    torque rollout, 2 threads       227312       1.940       249804       1.899

On random stimulations the Hill batch runs at 1.00x / 0.90x the torque arm that computes the
same tendons: its muscle kernel costs about what the torque rollout's per-step sensors and
Python-free loop save. (``oc_speed.py`` measures 1.55x on CMA-ES's rollouts, where the torque
arm's postures make its tendon paths cheaper.)
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from myomorph.envs import MorphologyEnv
from myomorph.envs.domains.arm_hill import TAU_MAX
from myomorph.morphologies import make_morphology
from myomorph.morphologies.hill import hill_test_arm
from myomorph.envs.hill_batch import HillBatch
from myomorph.tasks import Reaching


INTEGRATOR: str | None = None
BODY = "test"


def make_env(morphology: str, keep_tendons: bool = False) -> MorphologyEnv:
    """The benchmark's body with ``morphology`` (torque at ArmHill's limits); ``keep_tendons``
    builds a torque arm with the body's tendons, which it otherwise leaves out."""
    morph = make_morphology(morphology, **({"tau_max": TAU_MAX} if morphology == "torque" else {}))
    if keep_tendons:
        morph.reads_tendons = True
    if BODY == "arm_hill":
        from myomorph.models import arm_hill
        from myomorph.tasks import SmoothReach

        env = MorphologyEnv(arm_hill(), morph, SmoothReach())
    else:
        env = MorphologyEnv(hill_test_arm(), morph, Reaching())
    if INTEGRATOR is not None:
        env.model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{INTEGRATOR.upper()}")
    return env


def time_env(env: MorphologyEnv, actions: np.ndarray) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    return len(actions) * env.frame_skip / (time.perf_counter() - start)


def time_batch(batch: HillBatch, controls: np.ndarray) -> float:
    start = time.perf_counter()
    traj = batch.simulate(controls)
    elapsed = time.perf_counter() - start
    assert not traj.diverged.any()
    return controls.shape[0] * controls.shape[1] * batch.env.frame_skip / elapsed


class TorqueRollout:
    """``mujoco.rollout`` of the torque arm from its reset state, ctrl held per control step."""

    def __init__(self, batch: int, nthread: int, keep_tendons: bool = False) -> None:
        self.env = make_env("torque", keep_tendons)
        self.env.reset(seed=0)
        model = self.env.model
        state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_getState(model, self.env.data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.initial = np.tile(state, (batch, 1))
        self.datas = [mujoco.MjData(model) for _ in range(nthread)]
        self.pool = mj_rollout.Rollout(nthread=nthread) if nthread > 1 else None

    def rate(self, controls: np.ndarray) -> float:
        fs = self.env.frame_skip
        physics = np.repeat(controls, fs, axis=1)
        initial = self.initial[: len(controls)]
        start = time.perf_counter()
        if self.pool is not None:
            self.pool.rollout(self.env.model, self.datas, initial, physics)
        else:
            mj_rollout.rollout(self.env.model, self.datas[0], initial, physics)
        return physics.shape[0] * physics.shape[1] / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=90, help="control steps per simulation (0.9 s)")
    parser.add_argument("--batch", type=int, default=36)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument(
        "--integrator",
        choices=["euler", "implicitfast", "rk4"],
        default=None,
        help="override MuJoCo's integrator of both bodies (default: the MJCF's, RK4)",
    )
    parser.add_argument("--body", choices=["test", "arm_hill"], default="test")
    args = parser.parse_args()
    global INTEGRATOR, BODY
    INTEGRATOR, BODY = args.integrator, args.body

    rng = np.random.default_rng(0)
    stim = rng.uniform(0.0, 1.0, (args.batch, args.steps, 6)) ** 2
    torque = rng.uniform(-1.0, 1.0, (args.batch, args.steps, 2))
    hill_env = make_env("hill")
    batch = HillBatch(make_env("hill"))
    cores = os.cpu_count() or 1
    rollouts = {
        "torque rollout, 1 thread": TorqueRollout(args.batch, 1),
        "  with the tendons, 1 thread": TorqueRollout(args.batch, 1, keep_tendons=True),
    }
    if cores > 1:
        rollouts[f"torque rollout, {cores} threads"] = TorqueRollout(args.batch, cores)
    # warm up (numba kernels load from their cache or compile)
    time_env(hill_env, stim[0, :5])
    time_batch(batch, stim[:2, :5])
    for r in rollouts.values():
        r.rate(torque[:2, :5])

    rates: dict[str, list[float]] = {"hill env (1 simulation)": [], f"hill batch ({args.batch})": []}
    rates.update({name: [] for name in rollouts})
    for _ in range(args.rounds):
        rates["hill env (1 simulation)"].append(time_env(hill_env, stim[0]))
        rates[f"hill batch ({args.batch})"].append(time_batch(batch, stim))
        for name, r in rollouts.items():
            rates[name].append(r.rate(torque))
    med = {name: statistics.median(r) for name, r in rates.items()}
    base = med["torque rollout, 1 thread"]
    model = hill_env.model
    integrator = mujoco.mjtIntegrator(model.opt.integrator).name
    print(
        f"hill_speed ({args.body} arm): {args.batch} x {args.steps} control steps x "
        f"{hill_env.frame_skip} physics steps (dt {model.opt.timestep * 1e3:g} ms, {integrator}), median of {args.rounds} rounds; "
        f"muscle RK4 x{hill_env.morphology.n_substeps} substeps; mujoco {mujoco.__version__}, "
        f"{platform.processor() or platform.machine()}, {cores} cores"
    )
    print(f"{'run':32s} {'physics steps/s':>16s} {'vs torque rollout 1 thread':>27s}")
    for name, r in med.items():
        print(f"{name:32s} {r:16.0f} {r / base:27.3f}")
    ratio = med[f"hill batch ({args.batch})"] / base
    print(f"target hill batch >= 0.3x torque rollout (1 thread): {'met' if ratio >= 0.3 else 'NOT met'} ({ratio:.2f}x)")
    same_body = med[f"hill batch ({args.batch})"] / med["  with the tendons, 1 thread"]
    print(f"hill batch / torque rollout with the tendons (the same MuJoCo work), 1 thread: {same_body:.2f}x")


if __name__ == "__main__":
    main()
