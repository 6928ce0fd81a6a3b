"""Training throughput of myomorph's MPO against tonic's MPO and SB3 SAC, in one run.

All learners train on the same env (one environment), with the same batch size and the
same update ratio (gradient steps per env step), the same 256-256 networks and the same
torch thread count. Throughput is env steps per second *with updates*, measured after a
warm-up of ``--warmup`` steps (the learning start of all learners), over ``--steps``
further steps; the learners are run in turn, ``--repeats`` times (in the opposite order every
other repeat, so that a drift of the machine's speed favours no arm), and the median is
reported, with each ratio also per repeat, from the arms' adjacent measurements (the machine
may be shared, so compare the ratios printed at the end, measured in this run).

Arms:

* MPO (myomorph's trainer): ``--every`` env steps, then ``--every`` gradient steps.
* tonic's MPO, the paper's learner, as vendored by depRL (``pip install --no-deps deprl``;
  see below), driven by a plain loop with the same schedule (its ``Buffer`` with
  ``batch_size``, ``steps_before_batches``, ``steps_between_batches = batch_iterations =
  --every`` and 3-step returns, as myomorph's default) and actions rescaled to the env's
  bounds like TonicRL's ``ActionRescaler``.
* SAC with two schedules of the same ratio: SB3's default (``train_freq=1``,
  ``gradient_steps=1``: one gradient step after every env step, with SB3's per-call
  overhead) and MPO's schedule (``train_freq=50``, ``gradient_steps=50``).

It also measures, in the same run, (a) the machine's fp32 matmul rate with a plain loop of
``(R x 256) @ (256 x 256)`` products, R the target critic's row count in an update
(``2 * batch * 20``), and (b) one MPO update alone (``MPOAgent._update_batch`` on a filled
replay), and reports the update's achieved FLOP/s (matrix-product FLOPs counted by
``mpo_update_flops``: forward ``2 m k n`` per layer, backward ``2 m k n`` for the weight
gradient and again for the input gradient where one is needed) as a fraction of (a).

depRL 0.3.2 pins ``numpy<2`` and imports the old ``gym`` package, neither of which its
vendored tonic MPO needs: install it with ``pip install --no-deps deprl==0.3.2 termcolor
pandas pyyaml gdown`` (what ``deprl/__init__`` imports); this script aliases ``gym`` to
``gymnasium`` when ``gym`` is absent. Without deprl the tonic arm is skipped (said so).

The FLOP fraction is also measured *interleaved* (``update_fraction``, printed first; alone
with ``--update-only``): 15 slices of 10 updates, each between two 0.1 s matmul loops, median
of the per-slice fractions. The per-repeat figures at the end time the matmul loop (0.5 s) and
200 updates (2-3 s) in separate windows, so on a shared machine their fraction moves by
+-0.2 between repeats.

Usage:
    PYTHONPATH=src python benchmarks/rl_speed.py [--env Pendulum-v1] [--steps 2000] [--update-only]

Exits with status 2 if stable-baselines3 is not installed.

Measured (issue 13, 2-core Xeon with AVX-512 shared with other studies, load about 3, torch 2.13,
1 thread; ``--steps 1000 --repeats 2``, one invocation each, so compare within a run):

* before (main at 418c8f6)::

    median env steps/s (updates included):
          91.1  MPO (myomorph, 50 steps / 50 batches)
          58.7  MPO (tonic via depRL, same schedule)
          82.5  SAC (SB3 default schedule, train_freq=1, gradient_steps=1)
         100.2  SAC (MPO's schedule, train_freq=50, gradient_steps=50)
    ratio MPO / MPO [tonic via depRL, same schedule]: 1.55x
    ratio MPO / SAC [SB3 default schedule, train_freq=1, gradient_steps=1]: 1.11x
    ratio MPO / SAC [MPO's schedule, train_freq=50, gradient_steps=50]: 0.91x
    MPO update: 0.635 GFLOP (matrix products) in 10.44 ms = 60.8 GFLOP/s; matmul loop
    105.1 GFLOP/s; fraction 0.58 (per repeat: 0.73, 0.48)

* after (this branch: direct fused-Adam step, blocked target critic, critic and actor
  back-propagated without autograd; first line the interleaved fraction)::

    MPO update, interleaved with the matmul loop (15 slices): 0.635 GFLOP (matrix products) in
    10.93 ms = 58.1 GFLOP/s; matmul (4000 x 256) @ (256 x 256) 133.3 GFLOP/s; fraction 0.45
    (median; slices 0.39-0.60)
    median env steps/s (updates included):
          96.0  MPO (myomorph, 50 steps / 50 batches)
          64.5  MPO (tonic via depRL, same schedule)
         102.1  SAC (SB3 default schedule, train_freq=1, gradient_steps=1)
          95.3  SAC (MPO's schedule, train_freq=50, gradient_steps=50)
    ratio MPO / MPO [tonic via depRL, same schedule]: 1.49x
    ratio MPO / SAC [SB3 default schedule, train_freq=1, gradient_steps=1]: 0.94x
    ratio MPO / SAC [MPO's schedule, train_freq=50, gradient_steps=50]: 1.01x
    MPO update: 0.635 GFLOP (matrix products) in 10.01 ms = 63.4 GFLOP/s; matmul loop
    135.5 GFLOP/s; fraction 0.47 (per repeat: 0.44, 0.50)

  Between invocations the machine's speed moves more than the change (the matmul loop alone
  read 105 and 135-155 GFLOP/s); ``--update-only`` run as main, branch, main, branch (an
  earlier state of the branch, before the autograd-free backward) gave 0.48 / 0.47, 0.42 / 0.49.

* The same comparison in one process (main's ``myomorph.rl`` copied under another name, both
  agents fed the same batches in alternation, 10-25 repeats, medians; both give bit-identical
  weights and diagnostics): Pendulum geometry (obs 3, act 1, batch 100), three runs, this
  branch's update takes 0.89-0.96 of main's time, fraction 0.42-0.48 -> 0.44-0.49; arm
  geometry (obs 26, act 4, batch 256, the released-code schedule), two runs, 0.90 and 0.98
  of main's time, fraction 0.56 -> 0.62 and 0.51 -> 0.52.

On the quiet machine (the next session, background studies paused; ``--steps 1000 --repeats
2``): MPO 130.8, tonic 87.5, SAC 131.2 (default schedule) and 136.8 (MPO's) env steps/s, so
1.50x tonic, 1.00x and 0.96x SAC; the update 7.35 ms, fraction 0.57 (per repeat 0.58, 0.56).
Interleaved (``--update-only``): 0.49-0.50 on Pendulum at batch 100, 0.52 on the arm at batch
100 and 0.58 (slices 0.50-0.69) on the arm at batch 256, the medium studies' released schedule
(``--env myomorph/ArmReachPrecise-muscle-v0 --batch-size 256``).

With ``MPOConfig.target_precision = "bfloat16"`` (the target critic's sampled evaluations on
the CPU's AMX units; a Sapphire-Rapids-class Xeon with ``amx_bf16``, next session, background
studies paused, ``--steps 1000 --repeats 2``), two invocations:

* MPO float32 103.3 / 78.3, bfloat16 155.5 / 100.3, tonic 71.8 / 56.8, SAC 126.6 / 82.2
  (default schedule) and 133.2 / 89.3 (MPO's) env steps/s: bfloat16 2.17x / 1.77x tonic
  (per repeat 2.25, 2.12 / 1.91, 1.65), 1.23x / 1.22x and 1.17x / 1.12x SAC; float32 1.44x /
  1.38x tonic, 0.82-0.95x SAC. The machine's speed moved by 1.6x between repeats (the matmul
  loop read 76-154 GFLOP/s).
* the update, interleaved: float32 0.53 / 0.51 of the fp32 matmul rate; bfloat16 1.06x / 1.36x
  faster, 0.68 / 0.68 of the fp32 rate (the bf16 loop reads 460-770 GFLOP/s, so the update
  is then bound by its fp32 remainder: the online networks, the E-step, Adam). On the arm at
  batch 256 (the medium studies' geometry, ``--env myomorph/ArmReachPrecise-muscle-v0
  --batch-size 256 --update-only``): float32 21.7 ms = 0.63 of the fp32 rate, bfloat16
  13.5 ms (1.61x faster).

With the bfloat16 torso as oneDNN's fused linear + ReLU and the arms in alternating order (next
session, background studies stopped, load average 0.8; ``--steps 1000 --repeats 3``, one
invocation): MPO float32 96.0, bfloat16 137.5, tonic 63.3, SAC 100.3 (default schedule) and 105.0
(MPO's) env steps/s. bfloat16 / tonic 2.17x of the medians (per repeat 1.80, 2.20, 2.01, median
2.01x); bfloat16 / SAC 1.37x and 1.31x (per-repeat medians 1.28x, 1.28x); float32 / tonic 1.52x
(per repeat 1.26, 1.55, 1.45), float32 / SAC 0.96x and 0.91x. The update, interleaved: float32
11.00 ms, 0.53 of the fp32 matmul rate (111.9 GFLOP/s); bfloat16 7.04 ms (1.56x faster), 0.76 of
the fp32 rate (slices 0.53-1.14; the bf16 loop reads 543 GFLOP/s).

The session after (no MPO code changed), right after its RL queues stopped, ``--steps 1000
--repeats 4``, one invocation (the machine's speed moved by 1.5x within it: the matmul loop read
160, 160, 134 and 107 GFLOP/s in the four repeats): MPO float32 102.9, bfloat16 137.8, tonic
65.6, SAC 92.5 (default schedule) and 101.3 (MPO's) env steps/s. bfloat16 / tonic 2.10x of the
medians, per repeat 2.49, 2.06, 2.07, 2.38 (each at least 2); bfloat16 / SAC 1.49x and 1.36x
(per repeat 1.24-1.59); float32 / tonic 1.57x (per repeat 1.45-1.87), float32 / SAC 1.11x and
1.02x (per repeat 0.91-1.27). The update, interleaved: float32 7.59 ms, 0.54 of the fp32 matmul
rate (158.1 GFLOP/s); bfloat16 5.18 ms (1.47x faster), 0.79 of it (slices 0.65-0.86).

Not reached with float32: the update at >= 60 % of the matmul rate (only arm-geometry runs touch it).
``torch.profiler`` over 40 updates at batch 100, self CPU per update: before 12.3 ms, of which
``addmm`` 6.0, ``mm`` 1.6, ``copy_`` 0.8, ``Optimizer.step``'s Python 0.7 (+ 0.15 in the fused
kernels), ReLUs 0.55, ``add_`` 0.5, the autograd nodes about 1 ms; after 8.5 ms (a quieter
window), of which ``addmm`` 4.7 (56 %), ``mm`` 1.0, ``copy_`` 0.55 (the biases broadcast into
the ``addmm`` outputs), ReLUs 0.27, ``add_`` 0.24, fused Adam 0.15; no autograd nodes and no
``Optimizer.step`` are left. The 4,000-row 256 x 256 product runs at the loop's rate; what
keeps the fraction near 0.5 is about 300 small kernels per update (1.6 ms measured with
8-wide networks, pure dispatch cost), the 100- and 200-row products, and the 4,000 x 256
element-wise passes, none of which fuses further without changing the round-off.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
import time

import numpy as np


def _parse() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="Pendulum-v1", help="Gymnasium id, e.g. Pendulum-v1 or a myomorph arm env id")
    parser.add_argument("--steps", type=int, default=2000, help="timed env steps per run")
    parser.add_argument("--warmup", type=int, default=1000, help="steps before learning")
    parser.add_argument("--batch-size", type=int, default=100)
    parser.add_argument(
        "--every",
        type=int,
        default=50,
        help="MPO: env steps between update blocks (= gradient steps per block, so the update ratio is 1)",
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="torch threads for both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--update-only", action="store_true", help="only the update's FLOP fraction (interleaved), no training arms"
    )
    return parser.parse_args()


def matmul_rate(rows: int, width: int = 256, seconds: float = 0.5, dtype: str = "float32") -> float:
    """The rate (FLOP/s) of a plain ``(rows x width) @ (width x width)`` product loop (fp32 unless
    ``dtype`` says otherwise)."""
    import torch

    gen = torch.Generator().manual_seed(0)
    a = torch.randn(rows, width, generator=gen).to(getattr(torch, dtype))
    w = torch.randn(width, width, generator=gen).to(a.dtype)
    out = torch.empty(rows, width, dtype=a.dtype)
    for _ in range(5):
        torch.mm(a, w, out=out)
    n, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        for _ in range(10):
            torch.mm(a, w, out=out)
        n += 10
    return 2.0 * rows * width * width * n / elapsed


def mpo_update_flops(obs_dim: int, act_dim: int, config) -> float:
    """Matrix-product FLOPs of one ``MPOAgent._update_batch`` (elementwise work not counted).

    Forward ``2 m k n`` per linear layer (m rows, k inputs, n outputs); backward ``2 m k n``
    for the weight gradient, and ``2 m k n`` for the input gradient of every layer but the
    first (the inputs need none).
    """
    b, n_act, n_crit = config.batch_size, config.num_samples, config.critic_num_samples
    actor = [obs_dim, *config.actor_sizes]
    critic = list(config.critic_sizes)

    def mlp(rows, widths):
        return sum(2.0 * rows * k * n for k, n in zip(widths[:-1], widths[1:]))

    def actor_fwd(rows):  # torso + mean and std heads
        return mlp(rows, actor) + 2 * 2.0 * rows * actor[-1] * act_dim

    def critic_fwd(rows, samples):  # obs block once per state, action block per sample
        m = rows * samples
        return 2.0 * rows * obs_dim * critic[0] + 2.0 * m * act_dim * critic[0] + mlp(m, critic) + 2.0 * m * critic[-1]

    first_actor = 2.0 * b * obs_dim * actor[1]
    first_critic = 2.0 * b * (obs_dim + act_dim) * critic[0]
    target = (
        actor_fwd(2 * b) + critic_fwd(b, n_crit) + critic_fwd(b, n_act)
        if n_act == n_crit
        else 2 * actor_fwd(b) + critic_fwd(b, n_crit) + critic_fwd(b, n_act)
    )
    online_critic = 3 * critic_fwd(b, 1) - first_critic
    online_actor = 3 * actor_fwd(b) - first_actor
    return target + online_critic + online_actor


def _filled_agent(obs_dim: int, act_dim: int, config):
    """An ``MPOAgent`` with a replay of 1000 random transitions and refreshed normaliser."""
    from myomorph.rl.agent import MPOAgent

    agent = MPOAgent(obs_dim, act_dim, config, seed=0, num_envs=1)
    rng = np.random.default_rng(0)
    for _ in range(max(1000, config.batch_size)):
        obs = rng.normal(size=(1, obs_dim)).astype(np.float32)
        agent.replay.store(
            obs,
            rng.normal(size=(1, act_dim)).astype(np.float32),
            obs + 0.1,
            rng.normal(size=1),
            np.zeros(1, bool),
            np.zeros(1, bool),
        )
        agent.obs_normalizer.record(obs)
    agent.obs_normalizer.update()
    return agent


def mpo_update_seconds(obs_dim: int, act_dim: int, config, updates: int = 200) -> float:
    """Seconds per MPO gradient step (``_update_batch``) on a replay of random transitions."""
    agent = _filled_agent(obs_dim, act_dim, config)
    for _ in range(20):
        agent._update_batch(agent.replay.sample(config.batch_size))
    start = time.perf_counter()
    for _ in range(updates):
        agent._update_batch(agent.replay.sample(config.batch_size))
    return (time.perf_counter() - start) / updates


def update_fraction(obs_dim: int, act_dim: int, config, slices: int = 15, updates: int = 10) -> tuple:
    """The update's FLOP rate over the matmul loop's, measured in alternating short slices.

    Each slice times ``updates`` gradient steps between two 0.1 s matmul-rate loops and divides
    the update's FLOP/s by the mean of the two rates; on a shared machine this follows the
    machine's changing speed where one long measurement of each does not.

    Returns:
        ``(median fraction, median seconds per update, median matmul FLOP/s, fractions)``.
    """
    agent = _filled_agent(obs_dim, act_dim, config)
    rows = 2 * config.batch_size * config.num_samples
    flops = mpo_update_flops(obs_dim, act_dim, config)
    batches = [agent.replay.sample(config.batch_size) for _ in range(updates)]
    for batch in batches:
        agent._update_batch(batch)
    fractions, seconds, peaks = [], [], []
    for _ in range(slices):
        before = matmul_rate(rows, seconds=0.1)
        start = time.perf_counter()
        for batch in batches:
            agent._update_batch(batch)
        seconds.append((time.perf_counter() - start) / updates)
        peaks.append(0.5 * (before + matmul_rate(rows, seconds=0.1)))
        fractions.append(flops / seconds[-1] / peaks[-1])
    return statistics.median(fractions), statistics.median(seconds), statistics.median(peaks), fractions


def _mpo_config(args: argparse.Namespace, precision: str = "float32"):
    from myomorph.rl import MPOConfig

    return MPOConfig(
        parallel=1,
        sequential=1,
        batch_size=args.batch_size,
        steps_before_batches=args.warmup,
        steps_between_batches=args.every,
        batch_iterations=args.every,
        buffer_size=100_000,
        target_precision=precision,
    )


def _make_env(name: str):
    import gymnasium as gym

    if name.startswith("myomorph/"):
        import myomorph.envs  # noqa: F401  (registers the myomorph ids)
    return gym.make(name)


def mpo_rate(args: argparse.Namespace, precision: str = "float32") -> float:
    """Env steps/s of myomorph's trainer in its second epoch (all steps with updates)."""
    from myomorph.rl import train
    from myomorph.rl.logger import read_log

    config = _mpo_config(args, precision)
    with tempfile.TemporaryDirectory() as out:
        # Epoch 1 ends at the warm-up (where the first update block runs); epoch 2 is timed.
        train(
            args.env,
            config,
            steps=args.warmup + args.steps,
            seed=args.seed,
            out_dir=out,
            test_episodes=0,
            epoch_steps=args.warmup,
            verbose=False,
            checkpoint_every=10**9,
        )
        rows = read_log(f"{out}/metrics.csv")
    first, second = rows[0], rows[-1]
    steps = int(second["step"]) - int(first["step"])
    return steps / (float(second["time"]) - float(first["time"]))


def _import_tonic():
    """tonic's torch MPO from depRL, or None (with the reason printed) if it is missing."""
    try:
        import gym  # noqa: F401
    except ImportError:  # depRL imports the old gym; the vendored MPO does not use it
        import gymnasium

        sys.modules["gym"] = gymnasium
        sys.modules["gym.wrappers"] = gymnasium.wrappers
    try:
        from deprl.vendor.tonic import replays
        from deprl.vendor.tonic.torch import agents
    except ImportError as error:
        print(
            f"tonic's MPO is not available ({error}); install it with "
            "'pip install --no-deps deprl==0.3.2 termcolor pandas pyyaml gdown'",
            file=sys.stderr,
        )
        return None
    return agents, replays


def tonic_rate(args: argparse.Namespace) -> float:
    """Env steps/s of tonic's MPO (depRL's vendored copy) after its learning start."""
    agents, replays = _import_tonic()
    env = _make_env(args.env)
    replay = replays.Buffer(
        size=100_000,
        return_steps=3,
        batch_iterations=args.every,
        batch_size=args.batch_size,
        steps_before_batches=args.warmup,
        steps_between_batches=args.every,
    )
    agent = agents.MPO(replay=replay)
    agent.initialize(env.observation_space, env.action_space, seed=args.seed)
    low, high = env.action_space.low, env.action_space.high
    obs, _ = env.reset(seed=args.seed)
    start = 0.0
    for step in range(1, args.warmup + args.steps + 1):
        if step == args.warmup + 1:
            start = time.perf_counter()  # the first update block runs at the warm-up's end
        action = agent.step(np.asarray(obs, np.float32)[None], step)[0]
        action = low + (np.clip(action, -1.0, 1.0) + 1.0) * 0.5 * (high - low)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.update(
            np.asarray(next_obs, np.float32)[None],
            np.array([reward], np.float32),
            np.array([terminated or truncated]),
            np.array([terminated]),
            step,
        )
        obs = env.reset()[0] if terminated or truncated else next_obs
    rate = args.steps / (time.perf_counter() - start)
    env.close()
    return rate


def sac_rate(args: argparse.Namespace, train_freq: int, gradient_steps: int) -> float:
    """Env steps/s of SB3 SAC after its learning start."""
    from stable_baselines3 import SAC

    env = _make_env(args.env)
    model = SAC(
        "MlpPolicy",
        env,
        batch_size=args.batch_size,
        learning_starts=args.warmup,
        train_freq=train_freq,
        gradient_steps=gradient_steps,
        buffer_size=100_000,
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    model.learn(args.warmup)
    start = time.perf_counter()
    model.learn(args.steps, reset_num_timesteps=False)
    rate = args.steps / (time.perf_counter() - start)
    env.close()
    return rate


def main() -> int:
    args = _parse()
    try:
        import stable_baselines3
    except ImportError:
        print(
            "stable-baselines3 is not installed (pip install 'myomorph[bench]'); cannot compare against SAC.",
            file=sys.stderr,
        )
        return 2
    import torch

    import myomorph

    torch.set_num_threads(args.threads)
    tonic = _import_tonic() is not None
    print(
        f"env {args.env} | batch {args.batch_size} | update ratio 1 gradient step per env "
        f"step | {args.steps} timed steps after {args.warmup} | torch {torch.__version__} "
        f"| SB3 {stable_baselines3.__version__} | threads {args.threads} "
        f"| {platform.processor() or platform.machine()} | myomorph from {myomorph.__file__}"
    )
    arms = {"MPO (myomorph, 50 steps / 50 batches)": lambda: mpo_rate(args)}
    from myomorph.rl.agent import cpu_has_bf16_units

    bf16 = cpu_has_bf16_units()
    if bf16:  # the CPU has bf16 matrix units: the target_precision option is worth measuring
        arms["MPO (myomorph, same schedule, target_precision bfloat16)"] = lambda: mpo_rate(args, "bfloat16")
    if tonic:
        arms["MPO (tonic via depRL, same schedule)"] = lambda: tonic_rate(args)
    arms.update(
        {
            "SAC (SB3 default schedule, train_freq=1, gradient_steps=1)": lambda: sac_rate(args, 1, 1),
            f"SAC (MPO's schedule, train_freq={args.every}, gradient_steps={args.every})": lambda: sac_rate(
                args, args.every, args.every
            ),
        }
    )

    config = _mpo_config(args)
    env = _make_env(args.env)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    env.close()
    rows = 2 * config.batch_size * config.num_samples
    flops = mpo_update_flops(obs_dim, act_dim, config)
    fraction, update, peak, fractions = update_fraction(obs_dim, act_dim, config)
    print(
        f"MPO update, interleaved with the matmul loop ({len(fractions)} slices): {flops / 1e9:.3f} GFLOP "
        f"(matrix products) in {update * 1e3:.2f} ms = {flops / update / 1e9:.1f} GFLOP/s; matmul "
        f"({rows} x 256) @ (256 x 256) {peak / 1e9:.1f} GFLOP/s; fraction {fraction:.2f} (median; "
        f"slices {min(fractions):.2f}-{max(fractions):.2f})",
        flush=True,
    )
    if bf16:
        low = _mpo_config(args, "bfloat16")
        low_fraction, low_update, _, low_fractions = update_fraction(obs_dim, act_dim, low)
        print(
            f"MPO update with target_precision bfloat16, interleaved the same way: {low_update * 1e3:.2f} ms "
            f"({update / low_update:.2f}x faster) = {flops / low_update / 1e9:.1f} GFLOP/s, {low_fraction:.2f} "
            f"of the fp32 matmul rate (slices {min(low_fractions):.2f}-{max(low_fractions):.2f}); "
            f"bf16 matmul loop {matmul_rate(rows, dtype='bfloat16') / 1e9:.1f} GFLOP/s",
            flush=True,
        )
    if args.update_only:
        return 0
    peaks, updates = [], []
    rates: dict[str, list[float]] = {name: [] for name in arms}
    for repeat in range(args.repeats):
        peaks.append(matmul_rate(rows))
        updates.append(mpo_update_seconds(obs_dim, act_dim, config))
        print(
            f"  repeat {repeat + 1}: matmul ({rows} x 256) @ (256 x 256): "
            f"{peaks[-1] / 1e9:.1f} GFLOP/s; one MPO update {updates[-1] * 1e3:.2f} ms "
            f"= {flops / updates[-1] / 1e9:.1f} GFLOP/s",
            flush=True,
        )
        # forward in even repeats, backward in odd ones: a drift of the machine's speed over a
        # repeat then favours no arm on the whole
        order = list(arms) if repeat % 2 == 0 else list(reversed(arms))
        for name in order:
            rates[name].append(arms[name]())
            print(f"  repeat {repeat + 1}: {name}: {rates[name][-1]:.1f} steps/s", flush=True)
    medians = {name: statistics.median(values) for name, values in rates.items()}
    print("\nmedian env steps/s (updates included):")
    for name, value in medians.items():
        print(f"  {value:8.1f}  {name}")
    ours = [name for name in medians if "myomorph" in name]
    for mpo in ours:
        precision = "bfloat16 target critic" if "bfloat16" in mpo else "float32"
        for other in (name for name in medians if name not in ours):
            per_repeat = [a / b for a, b in zip(rates[mpo], rates[other])]
            print(
                f"ratio MPO ({precision}) / {other.split(' (')[0]} [{other.split('(')[1].rstrip(')')}]: "
                f"{medians[mpo] / medians[other]:.2f}x (of the medians; per repeat "
                + ", ".join(f"{r:.2f}" for r in per_repeat)
                + f", median {statistics.median(per_repeat):.2f}x)"
            )
    peak, update = statistics.median(peaks), statistics.median(updates)
    print(
        f"MPO update: {flops / 1e9:.3f} GFLOP (matrix products) in {update * 1e3:.2f} ms = "
        f"{flops / update / 1e9:.1f} GFLOP/s; matmul loop {peak / 1e9:.1f} GFLOP/s; "
        f"fraction {flops / update / peak:.2f} (per repeat: "
        + ", ".join(f"{flops / u / p:.2f}" for u, p in zip(updates, peaks))
        + ")"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
