"""Env steps per second of the myomorph arm envs against Gymnasium's Reacher-v5, in one run.

    python benchmarks/env_speed.py [--steps 20000] [--rounds 5]

Each env is stepped with pre-drawn uniform random actions through ``gymnasium.make`` (the same
wrappers for every env), resetting on episode end. Rounds interleave the envs so that machine
noise hits them alike; the median rate over rounds is reported with ratios against the torque env
and against Reacher-v5; the last column is the same ratio per second of this thread's CPU time,
which leaves out the time other processes held the core. Targets (issue 2, issue 13): muscle >=
0.95x torque; every myomorph env >= 1.0x Reacher-v5.

Measured (issue 13) on the shared 2-core machine while the lead's four study processes ran
(load average 8), ``python benchmarks/env_speed.py``:

    env                                         steps/s  vs torque  vs Reacher-v5  vs torque (CPU time)
    muscle                                        38686      0.955          1.130                 0.962
    torque                                        40507      1.000          1.183                 1.000
    pd                                            40111      0.990          1.172                 0.997
    lowpass-fast                                  39218      0.968          1.146                 0.980
    lowpass-slow                                  39962      0.987          1.168                 0.992
    muscle (reference, Python per step)            4435      0.109          0.130                 0.111
    Reacher-v5                                    34227      0.845          1.000                 0.846
    target muscle >= 0.95x torque: met; native envs >= 1.0x Reacher-v5: met

Before (the same load, minutes earlier): muscle 0.948-0.949x torque. What changed: the muscle's
``observe`` writes l_i and F_i into kept buffers with positional ``out`` and returns the same list
(no allocations), and the lazy ``info["actuator"]`` copies ``qfrc_actuator`` from a kept view and
slices the observation only when read. Wall-clock ratios move by 1-2 % between runs on this
machine; instruction counts do not. Per env step, counted by valgrind (``OPENBLAS_NUM_THREADS=1
valgrind --tool=callgrind``, 4000 minus 2000 steps of the loop in :func:`rate`, BLAS idle loop
left out): torque 215.9k, muscle 225.6k before (0.957x), 222.0k after (0.973x). The rest of the
gap is MuJoCo's (muscle gain and bias, activation integration: about 4.4k instructions, the part
lowpass-fast shares) and the two ufunc calls l + l_ref and -F (about 1.8k each; no single NumPy
call computes both, and MuJoCo has no array holding either).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import myomorph  # noqa: F401  (registers the envs)

ENVS = {
    "muscle": "myomorph/ArmReachPrecise-muscle-v0",
    "torque": "myomorph/ArmReachPrecise-torque-v0",
    "pd": "myomorph/ArmReachPrecise-pd-v0",
    "lowpass-fast": "myomorph/ArmReachPrecise-lowpass-fast-v0",
    "lowpass-slow": "myomorph/ArmReachPrecise-lowpass-slow-v0",
    "muscle (reference, Python per step)": (
        "myomorph/ArmReachPrecise-muscle-v0",
        {"morphology_kwargs": {"implementation": "reference"}},
    ),
    "Reacher-v5": "Reacher-v5",
}


def rate(env: gym.Env, actions: np.ndarray) -> tuple[float, float]:
    """Steps per second over the given actions: per wall-clock second and per second of this
    thread's CPU time (which leaves out the time other processes held the core)."""
    env.reset(seed=0)
    start, start_cpu = time.perf_counter(), time.thread_time()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start), len(actions) / (time.thread_time() - start_cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()

    envs, actions = {}, {}
    for name, spec in ENVS.items():
        env_id, kwargs = (spec, {}) if isinstance(spec, str) else spec
        envs[name] = gym.make(env_id, **kwargs)
        space = envs[name].action_space
        rng = np.random.default_rng(0)
        actions[name] = rng.uniform(space.low, space.high, size=(args.steps, *space.shape))
        rate(envs[name], actions[name][:200])  # warm up
    rates = {name: [] for name in envs}
    cpu_rates = {name: [] for name in envs}
    for _ in range(args.rounds):
        for name, env in envs.items():
            wall, cpu = rate(env, actions[name])
            rates[name].append(wall)
            cpu_rates[name].append(cpu)
    med = {name: statistics.median(r) for name, r in rates.items()}
    cpu = {name: statistics.median(r) for name, r in cpu_rates.items()}
    print(
        f"env_speed: {args.steps} steps x {args.rounds} rounds, median; mujoco {mujoco.__version__}, "
        f"gymnasium {gym.__version__}, {platform.processor() or platform.machine()}; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    print(f"{'env':40s} {'steps/s':>10s} {'vs torque':>10s} {'vs Reacher-v5':>14s} {'vs torque (CPU time)':>21s}")
    for name, r in med.items():
        print(
            f"{name:40s} {r:10.0f} {r / med['torque']:10.3f} {r / med['Reacher-v5']:14.3f} "
            f"{cpu[name] / cpu['torque']:21.3f}"
        )
    ok_muscle = med["muscle"] >= 0.95 * med["torque"]
    ok_reacher = all(med[n] >= med["Reacher-v5"] for n in ("muscle", "torque", "pd", "lowpass-fast", "lowpass-slow"))
    print(
        f"target muscle >= 0.95x torque: {'met' if ok_muscle else 'NOT met'}; "
        f"native envs >= 1.0x Reacher-v5: {'met' if ok_reacher else 'NOT met'}"
    )


if __name__ == "__main__":
    main()
