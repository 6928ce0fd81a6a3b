"""Speed of the Biped: env steps/s and physics steps/s, muscle and torque, against Walker2d-v5.

    python benchmarks/biped_speed.py [--rounds 3] [--steps 3000]

* env: the registered hopping env (``myomorph/BipedHop-{muscle,torque}-v0``, standing start)
  with uniform random actions, reset on termination; the rate counts the time in ``step`` only
  (a Biped reset settles for 100 physics steps, and random torques fall more often than random
  stimulations); resets per step are reported.
* physics: ``mujoco.mj_step`` on the same compiled model from the standing state with random
  controls, resetting to standing every 500 steps (the fallen body has other contacts); with it,
  the mean number of contacts, constraint rows (``nefc``) and solver iterations per step.
* Walker2d-v5 (Gymnasium): the same two measures (its frame skip is 4, timestep 0.002).
* the torque Biped's physics once more with Walker2d-v5's solver tolerance (1e-8 instead of the
  released 1e-10) and once with Euler instead of RK4, to split the per-step cost.

Medians over rounds; the machine's other load shows in the spread, so rerun before comparing.

Why a Biped physics step costs about 1.6-2x Walker2d-v5's (both RK4, timestep 0.002): RK4
evaluates the dynamics four times per step (with Euler the torque Biped steps 3.8x faster), on
14 dofs instead of 9 (the planar root, 7 hinges and 4 knee slides); the 4 knee-coupling equality
rows are always in the constraint problem and the feet make more contacts (10-16 constraint rows
per step against Walker2d's 5). The released solver tolerance 1e-10 (Walker2d: 1e-8) matters
little: Newton needs 1.2-1.7 iterations per step either way (1e-8: 1.03x on a quiet machine).

Muscle vs torque: the muscle Biped's 14 muscles are native actuators (filter dynamics, muscle
gain and bias), so no Python runs per physics step and the env rates are equal (1.01x measured
with the machine quiet, 1.11x loaded). Per physics step the muscle model costs ~13 % more (0.87x):
14 actuators with muscle curves and 14 activation states in each of the 4 RK4 stages instead of 7
motors, and random stimulations keep the body on its feet longer than random 600 N m torques
(3.0 contacts and 16 constraint rows per step against 1.4 and 10). Per env step the Python
work (observation, reward, health check) is the same for both and dominates.

One run, 16:09 UTC on 2026-12-15 (load ~4 on 2 cores; --rounds 3 --steps 3000):

    body          env steps/s  physics steps/s  resets/step  ncon  nefc  solver it
    muscle               2294            12634         0.02   3.0  15.8       1.23
    torque               2281            14547         0.03   1.4  10.1       1.72
    Walker2d-v5          4710            23208         0.05   1.0   4.9       1.41
    muscle / torque: env 1.01x, physics 0.87x (target >= 0.95x: env steps/s)
    per physics step, Biped torque costs 1.60x Walker2d-v5's
    torque Biped physics with tolerance 1e-8: 1.03x; with Euler: 3.81x
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import myomorph  # noqa: F401  (registers the envs)


def biped_env(morphology: str):
    """The registered hopping env of a morphology, unwrapped (no time limit)."""
    return gym.make(f"myomorph/BipedHop-{morphology}-v0").unwrapped


def env_rate(env, steps: int, seed: int = 0) -> tuple[float, float]:
    """(env steps/s counting only the time in ``step``, resets per env step)."""
    env.reset(seed=seed)
    low, high = env.action_space.low, env.action_space.high
    actions = np.random.default_rng(seed).uniform(low, high, size=(steps, low.size))
    resets, stepping = 0, 0.0
    for a in actions:
        start = time.perf_counter()
        *_, term, trunc, _ = env.step(a)
        stepping += time.perf_counter() - start
        if term or trunc:
            env.reset()
            resets += 1
    return steps / stepping, resets / steps


def physics_rate(model: mujoco.MjModel, data0: mujoco.MjData, steps: int, seed: int = 0) -> tuple[float, dict]:
    """(physics steps/s, mean ncon / nefc / solver iterations per step)."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    ctrl = rng.uniform(lo, hi, size=(steps, model.nu))
    start = time.perf_counter()
    for k in range(steps):
        if k % 500 == 0:
            data.qpos[:], data.qvel[:] = data0.qpos, data0.qvel
            if model.na:
                data.act[:] = 0.0
        data.ctrl[:] = ctrl[k]
        mujoco.mj_step(model, data)
    rate = steps / (time.perf_counter() - start)
    # the counts, in a second untimed pass
    ncon = nefc = niter = 0
    for k in range(min(steps, 2000)):
        if k % 500 == 0:
            data.qpos[:], data.qvel[:] = data0.qpos, data0.qvel
            if model.na:
                data.act[:] = 0.0
        data.ctrl[:] = ctrl[k]
        mujoco.mj_step(model, data)
        ncon, nefc, niter = ncon + data.ncon, nefc + data.nefc, niter + int(data.solver_niter[0])
    n = min(steps, 2000)
    return rate, {"ncon": ncon / n, "nefc": nefc / n, "iterations": niter / n}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args()
    print(f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}, {platform.processor() or platform.machine()}")
    rows, counts = {}, {}
    for name in ("muscle", "torque", "Walker2d-v5"):
        if name == "Walker2d-v5":
            env = gym.make("Walker2d-v5")
            inner = env.unwrapped
            model, data0 = inner.model, mujoco.MjData(inner.model)
            env.reset(seed=0)
            data0.qpos[:], data0.qvel[:] = inner.data.qpos, inner.data.qvel
        else:
            env = biped_env(name)
            env.reset(seed=0)
            model, data0 = env.model, mujoco.MjData(env.model)
            data0.qpos[:], data0.qvel[:] = env.data.qpos, env.data.qvel
        envs, phys, share = [], [], []
        for r in range(args.rounds):
            rate, reset_share = env_rate(env, args.steps, seed=r)
            envs.append(rate)
            share.append(reset_share)
            rate, counts[name] = physics_rate(model, data0, 5 * args.steps, seed=r)
            phys.append(rate)
        rows[name] = (
            statistics.median(envs),
            statistics.median(phys),
            statistics.median(share),
            getattr(env.unwrapped, "frame_skip", None),
            model.opt.integrator,
            model.nv,
        )
    # the torque Biped's physics with Walker2d's tolerance, and with Euler
    variants = {}
    env = biped_env("torque")
    env.reset(seed=0)
    data0 = mujoco.MjData(env.model)
    data0.qpos[:], data0.qvel[:] = env.data.qpos, env.data.qvel
    for label, edit in (
        ("tolerance 1e-8", ("tolerance", 1e-8)),
        ("Euler", ("integrator", mujoco.mjtIntegrator.mjINT_EULER)),
    ):
        model = env.model
        saved = getattr(model.opt, edit[0])
        setattr(model.opt, edit[0], edit[1])
        variants[label] = statistics.median(
            physics_rate(model, data0, 5 * args.steps, seed=r)[0] for r in range(args.rounds)
        )
        setattr(model.opt, edit[0], saved)
    print(
        f"{'body':<12} {'env steps/s':>12} {'physics steps/s':>16} {'resets/step':>12} "
        f"{'frame skip':>10} {'integrator':>10} {'nv':>4} {'ncon':>5} {'nefc':>5} {'solver it':>9}"
    )
    for name, (e, p, s, fs, integ, nv) in rows.items():
        c = counts[name]
        print(
            f"{name:<12} {e:12.0f} {p:16.0f} {s:12.2f} {fs!s:>10} {mujoco.mjtIntegrator(integ).name:>10} {nv:4d}"
            f" {c['ncon']:5.1f} {c['nefc']:5.1f} {c['iterations']:9.2f}"
        )
    m, t, w = rows["muscle"], rows["torque"], rows["Walker2d-v5"]
    print(f"muscle / torque: env {m[0] / t[0]:.2f}x, physics {m[1] / t[1]:.2f}x (target >= 0.95x)")
    print(f"per physics step, Biped torque costs {w[1] / t[1]:.2f}x Walker2d-v5's")
    for label, rate in variants.items():
        print(f"torque Biped physics with {label}: {rate:.0f} steps/s ({rate / t[1]:.2f}x the released settings)")


if __name__ == "__main__":
    main()
