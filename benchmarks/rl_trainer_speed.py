"""Where the MPO trainer's time goes with the released code's schedule, measured in one run.

The schedule of the medium-budget studies (``agent_preset = "released-code"``: batch 256, 30
batch iterations every 1000 env steps, 1 worker x 10 sequential envs, one torch thread) on a
muscle precise-reaching env. Four arms, run in turn ``--repeats`` times (medians reported; the
machine may be shared, so read the ratios, measured in this run):

* **raw env**: the 10 envs stepped in turn with ``env.step`` (random actions mapped onto the
  action bounds beforehand), resetting finished episodes: the cost no trainer can avoid.
* **trainer, no updates**: ``myomorph.rl.train`` with the learning start beyond the run, so
  every cost but the updates: the vector env and its packets, the batched policy inference
  over the 10 envs, the replay writes, the normaliser records, the episode statistics and the
  log row. Its excess over the raw env is the trainer's overhead.
* **update only**: ``MPOAgent.update()`` (30 gradient steps on batches of 256 and the
  normaliser refresh) on a filled replay, per 1000 env steps.
* **trainer**: ``train`` with updates, in its second epoch (the first holds the learning
  start).

Test episodes are switched off in all arms (``test_episodes = 0``); they cost what their env
steps and single-row inferences cost, ``test_episodes * 1000`` steps per epoch.

Usage:
    PYTHONPATH=src python benchmarks/rl_trainer_speed.py [--steps 3000] [--repeats 2]

Measured (issue 13; 2-core Xeon shared with other studies, load 3-4.5, ``--steps 3000
--repeats 2``; each arm runs in its own window, so the per-step differences "the rest" are
within the noise, read the ratios):

* main at 418c8f6::

         27906 steps/s      35.8 us  raw env
          9715 steps/s     102.9 us  trainer, no updates
          1409 steps/s     709.6 us  update only (per 1000 steps)
          1332 steps/s     750.9 us  trainer
    trainer overhead without updates: 67.1 us per step = 187.3% of the raw env step

  (a second invocation: 49.3 / 107.9 / 908.7 / 963.0 us, overhead 119 %, updates 94 % of
  the trainer's time)

* this branch (copy-free in-process vector env, whole-row n-step writes, cheaper normaliser
  record, no module calls in the actor)::

         34925 steps/s      28.6 us  raw env
         14132 steps/s      70.8 us  trainer, no updates
          1327 steps/s     753.6 us  update only (per 1000 steps)
          1530 steps/s     653.7 us  trainer
    trainer overhead without updates: 42.1 us per step = 147.1% of the raw env step

  (a second invocation, load 4.5: 39.7 / 89.5 / 843.5 / 1042.5 us, overhead 125 %)

  and with the final branch (the update's critic and actor back-propagated without
  autograd as well)::

         26507 steps/s      37.7 us  raw env
         11732 steps/s      85.2 us  trainer, no updates
          1449 steps/s     689.9 us  update only (per 1000 steps)
          1317 steps/s     759.1 us  trainer
    trainer overhead without updates: 47.5 us per step = 125.9% of the raw env step
    trainer with updates: 759.1 us per step; raw env + update only = 727.6 us (updates 91% of
    the trainer's time); the rest 31.5 us = 83.4% of the raw env step; trainer / raw env = 0.050

* In one process (20 alternating slices of 500 env steps; main's ``myomorph.rl`` copied
  under another name, with gymnasium's ``SyncVectorEnv`` as main builds it): raw env 43.6 us
  per step, main's trainer loop 116.0 us (overhead 166 % of the raw step), this branch's
  94.3 us (121 %); branch / main loop time 0.84.

What is left of the overhead, per 10-env vector step (about 400 us beyond the raw env's
10 steps): the policy's inference (16 torch operations on 10 rows, 80-110 us alone, about
190 us inside the loop, where the env's code has evicted torch's from the caches), the
group's packet assignments (about 30 us), the replay write (15-40 us) and the normaliser
record (10-20 us). With updates this is 4-6 % of the trainer's time; "a few percent beyond
the raw env step" is not reached (it would need the policy evaluated without torch's
per-operation cost, which changes the numbers).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time

import numpy as np

ENV = "myomorph/ArmReachPrecise-muscle-v0"


def _parse() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default=ENV)
    parser.add_argument("--steps", type=int, default=3000, help="timed env steps per arm (a multiple of 1000)")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--sequential", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def released_config(args: argparse.Namespace, **changes):
    """The released-code MPOConfig of the muscle morphology, one worker, one torch thread."""
    from myomorph.envs.domains.arm_mujoco import AGENT_PRESETS
    from myomorph.rl import MPOConfig

    preset = AGENT_PRESETS["released-code"]["muscle"]
    base = dict(parallel=1, sequential=args.sequential, torch_threads=1, steps_before_batches=1000)
    return MPOConfig.from_dict({**preset, **base, **changes})


def raw_env_rate(args: argparse.Namespace) -> float:
    """Env steps/s of the K envs stepped in turn (no learner)."""
    import gymnasium as gym

    import myomorph.envs  # noqa: F401  (registers the ids)

    envs = [gym.make(args.env) for _ in range(args.sequential)]
    for i, env in enumerate(envs):
        env.reset(seed=args.seed + i)
    space = envs[0].action_space
    rng = np.random.default_rng(args.seed)
    rounds = args.steps // args.sequential
    actions = rng.uniform(space.low, space.high, (rounds, args.sequential, space.shape[0])).astype(space.dtype)
    start = time.perf_counter()
    for r in range(rounds):
        for i, env in enumerate(envs):
            _, _, term, trunc, _ = env.step(actions[r, i])
            if term or trunc:
                env.reset()
    rate = rounds * args.sequential / (time.perf_counter() - start)
    for env in envs:
        env.close()
    return rate


def trainer_rate(args: argparse.Namespace, updates: bool) -> float:
    """Env steps/s of ``train`` in its second epoch (``--steps`` long, as is the first).

    The timed epoch holds ``--steps / 1000`` update blocks and one log row, as an epoch of a
    study does (theirs are 50,000 steps long).
    """
    from myomorph.rl import train
    from myomorph.rl.logger import read_log

    config = released_config(args) if updates else released_config(args, steps_before_batches=10**9)
    with tempfile.TemporaryDirectory() as out:
        train(
            args.env,
            config,
            steps=2 * args.steps,
            seed=args.seed,
            out_dir=out,
            test_episodes=0,
            epoch_steps=args.steps,
            verbose=False,
            checkpoint_every=10**9,
        )
        rows = read_log(f"{out}/metrics.csv")
    return args.steps / (float(rows[-1]["time"]) - float(rows[0]["time"]))


def update_seconds(args: argparse.Namespace, blocks: int = 4) -> float:
    """Seconds of one ``MPOAgent.update()`` (30 batches of 256) on a replay of env transitions."""
    import gymnasium as gym

    import myomorph.envs  # noqa: F401
    from myomorph.rl.agent import MPOAgent
    from myomorph.rl.envs import ActionRescaler

    env = gym.make(args.env)
    rescale = ActionRescaler(env.action_space)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    config = released_config(args)
    agent = MPOAgent(obs_dim, act_dim, config, seed=args.seed, num_envs=1)
    rng = np.random.default_rng(args.seed)
    obs, _ = env.reset(seed=args.seed)
    for _ in range(2000):
        action = rng.uniform(-1, 1, act_dim).astype(np.float32)
        next_obs, reward, term, trunc, _ = env.step(rescale(action))
        agent.replay.store(obs[None], action[None], next_obs[None], np.array([reward]), [term], [trunc])
        agent.obs_normalizer.record(obs[None])
        obs = env.reset()[0] if term or trunc else next_obs
    env.close()
    agent.update()
    start = time.perf_counter()
    for _ in range(blocks):
        agent.update()
    return (time.perf_counter() - start) / blocks


def main() -> int:
    args = _parse()
    if args.steps % 1000:
        print("--steps must be a multiple of 1000", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(1)
    config = released_config(args)
    print(
        f"env {args.env} | released-code schedule: batch {config.batch_size}, {config.batch_iterations} batches "
        f"every {config.steps_between_batches} steps | {config.parallel} x {config.sequential} envs | "
        f"{args.steps} timed steps | torch {torch.__version__}, 1 thread"
    )
    arms = {
        "raw env": lambda: raw_env_rate(args),
        "trainer, no updates": lambda: trainer_rate(args, updates=False),
        "update only (per 1000 steps)": lambda: 1000.0 / update_seconds(args),
        "trainer": lambda: trainer_rate(args, updates=True),
    }
    rates: dict[str, list[float]] = {name: [] for name in arms}
    for repeat in range(args.repeats):
        for name, run in arms.items():
            rates[name].append(run())
            print(f"  repeat {repeat + 1}: {name}: {rates[name][-1]:.0f} steps/s", flush=True)
    med = {name: statistics.median(v) for name, v in rates.items()}
    per_step = {name: 1e6 / v for name, v in med.items()}  # microseconds per env step
    raw, loop, upd, full = (per_step[name] for name in arms)
    print("\nmedian env steps/s, and microseconds per env step:")
    for name in arms:
        print(f"  {med[name]:8.0f} steps/s  {per_step[name]:8.1f} us  {name}")
    print(
        f"trainer overhead without updates: {loop - raw:.1f} us per step = {(loop - raw) / raw:.1%} of the raw env step"
    )
    print(
        f"trainer with updates: {full:.1f} us per step; raw env + update only = {raw + upd:.1f} us "
        f"(updates {upd / full:.0%} of the trainer's time); the rest {full - raw - upd:.1f} us = "
        f"{(full - raw - upd) / raw:.1%} of the raw env step; trainer / raw env = {med['trainer'] / med['raw env']:.3f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
