"""Speed of the Biped: env steps/s and physics steps/s, muscle and torque, against Walker2d-v5.

    python benchmarks/biped_speed.py [--rounds 3] [--steps 3000]

* env: the hopping env (standing start) with uniform random actions, reset on termination; the
  rate counts the time in ``step`` only (a Biped reset settles for 100 physics steps, and random
  torques fall more often than random stimulations); resets per step are reported. Built here as
  MorphologyEnv (the registered ids replace this once the Biped domain is merged).
* physics: ``mujoco.mj_step`` on the same compiled model from the standing state with random
  controls, resetting to standing every 500 steps (the fallen body has other contacts).
* Walker2d-v5 (Gymnasium): the same two measures (its frame skip is 4, timestep 0.002).

Medians over rounds; the machine's other load shows in the spread, so rerun before comparing.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

from myomorph.envs.base import MorphologyEnv
from myomorph.models import biped
from myomorph.morphologies import MuscleParams
from myomorph.tasks.hopping import Hopping


def biped_env(morphology: str) -> MorphologyEnv:
    if morphology == "torque":
        kwargs = {"tau_max": 600.0}
    else:
        kwargs = {"f_max": 5000.0, "vmax": 1.0}
        if "eps_numerator" in {f.name for f in dataclasses.fields(MuscleParams)}:
            kwargs["eps_numerator"] = True
    return MorphologyEnv(biped(), morphology, Hopping(), morphology_kwargs=kwargs)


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


def physics_rate(model: mujoco.MjModel, data0: mujoco.MjData, steps: int, seed: int = 0) -> float:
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
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args()
    print(f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}, {platform.processor() or platform.machine()}")
    rows = {}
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
            phys.append(physics_rate(model, data0, 5 * args.steps, seed=r))
        rows[name] = (statistics.median(envs), statistics.median(phys), statistics.median(share),
                      getattr(env.unwrapped, "frame_skip", None), model.opt.integrator, model.nv)
    print(f"{'body':<12} {'env steps/s':>12} {'physics steps/s':>16} {'resets/step':>12} "
          f"{'frame skip':>10} {'integrator':>10} {'nv':>4}")
    for name, (e, p, s, fs, integ, nv) in rows.items():
        print(f"{name:<12} {e:12.0f} {p:16.0f} {s:12.2f} {fs!s:>10} {mujoco.mjtIntegrator(integ).name:>10} {nv:4d}")
    m, t, w = rows["muscle"], rows["torque"], rows["Walker2d-v5"]
    print(f"muscle / torque: env {m[0] / t[0]:.2f}x, physics {m[1] / t[1]:.2f}x (target >= 0.95x)")
    print(f"per physics step, Biped torque costs {w[1] / t[1]:.2f}x Walker2d-v5's")


if __name__ == "__main__":
    main()
