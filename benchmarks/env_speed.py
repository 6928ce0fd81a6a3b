"""Env steps per second of the myomorph arm envs against Gymnasium's Reacher-v5, in one run.

    python benchmarks/env_speed.py [--steps 20000] [--rounds 5]

Each env is stepped with pre-drawn uniform random actions through ``gymnasium.make`` (the same
wrappers for every env), resetting on episode end. Rounds interleave the envs so that machine
noise hits them alike; the median rate over rounds is reported with ratios against the torque env
and against Reacher-v5. Targets (issue 2): muscle >= 0.95x torque; every myomorph env >= 1.0x
Reacher-v5.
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


def rate(env: gym.Env, actions: np.ndarray) -> float:
    """Steps per second over the given actions."""
    env.reset(seed=0)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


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
    for _ in range(args.rounds):
        for name, env in envs.items():
            rates[name].append(rate(env, actions[name]))
    med = {name: statistics.median(r) for name, r in rates.items()}
    print(
        f"env_speed: {args.steps} steps x {args.rounds} rounds, median; mujoco {mujoco.__version__}, "
        f"gymnasium {gym.__version__}, {platform.processor() or platform.machine()}"
    )
    print(f"{'env':40s} {'steps/s':>10s} {'vs torque':>10s} {'vs Reacher-v5':>14s}")
    for name, r in med.items():
        print(f"{name:40s} {r:10.0f} {r / med['torque']:10.3f} {r / med['Reacher-v5']:14.3f}")
    ok_muscle = med["muscle"] >= 0.95 * med["torque"]
    ok_reacher = all(med[n] >= med["Reacher-v5"] for n in ("muscle", "torque", "pd", "lowpass-fast", "lowpass-slow"))
    print(
        f"target muscle >= 0.95x torque: {'met' if ok_muscle else 'NOT met'}; "
        f"native envs >= 1.0x Reacher-v5: {'met' if ok_reacher else 'NOT met'}"
    )


if __name__ == "__main__":
    main()
