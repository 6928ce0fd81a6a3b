"""Training loop: vector envs, epochs with deterministic tests, metrics rows, exact resume.

The run directory is written through ``myomorph.rundir`` (the service every learner uses):
one ``metrics.csv`` row per epoch, ``checkpoint.pkl`` (a pickle, for resuming), ``policy.pt``
(weights only, safe to share; written with every checkpoint), ``policy_best.pt`` (the same, of
the epoch with the highest mean test return so far: written whenever an epoch beats it; its
header's ``trained`` names the epoch), ``result.json``.

Exact resume. A checkpoint is written at the end of an epoch (after its test episodes and
its log row). It holds the agent (networks, targets, optimisers, dual variables,
normalisers, replay, torch and numpy generator states), the loop counters, the running
episode statistics, the current observations, and the environments' state. The last one of
a runner's run holds no replay: that run never trains on (its step count is part of its id),
and the replay is most of the file (``drop_replay`` slims older runs the same way):

* ``env_state="pickle"`` (chosen by ``auto`` when the envs pickle): each worker pickles its
  envs (physics, RNGs, time-limit counters), so episodes run across epoch boundaries and a
  resumed run continues them;
* ``env_state="reseed"``: every epoch starts by resetting all training envs with seeds from
  ``(root seed, epoch)``; the unfinished episodes of the previous epoch are dropped from the
  statistics and cut in the replay (their last transition still bootstraps). Choose
  ``epoch_steps`` much longer than ``num_envs * episode length`` in this mode.

Either way, training N steps straight and training N/2 then resuming to N give identical
logs (apart from the timing columns) and identical weights, provided N/2 is a multiple of
``epoch_steps`` and the torch thread count is the same (CPU only).
"""

from __future__ import annotations

import functools
import pickle
import shutil
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from myomorph.rl.agent import MPOAgent
from myomorph.rl.config import MPOConfig, TrainSchedule
from myomorph.rl.envs import ActionRescaler, EnvSpec, flatten_packet, make_env, make_vector_env
from myomorph.rl.logger import COLUMNS, progress_line, tensorboard_writer
from myomorph.rl.policy_file import BEST_POLICY, POLICY, save_policy_file
from myomorph.rundir import RunContext, run_in_dir, seed_sequence, store
from myomorph.rundir.context import read_checkpoint

MAX_TEST_EPISODE_STEPS = 100_000

AGENT, TRAIN_ENVS, TEST_ENVS = 0, 1, 2
"""Random streams of a run (``myomorph.rundir.seed_sequence`` keys): ``AGENT`` (network init,
exploration, update and replay sampling), ``(TRAIN_ENVS, epoch)`` (training env seeds at the
start of ``epoch``: epoch 0 only in the ``pickle`` env-state mode, every epoch in ``reseed``)
and ``(TEST_ENVS, epoch)`` (the deterministic test episodes of ``epoch``)."""

REPORT = {"metrics": ["test_return_mean"], "x": "step", "logy": False}
"""What ``myomorph report`` draws for an MPO run by default: the learning curve."""


def int_seeds(root_seed: int, count: int, stream: int | tuple) -> list[int]:
    """``count`` 32-bit integer seeds (for ``env.reset(seed=...)``) from one stream."""
    return [int(s) for s in seed_sequence(root_seed, stream).generate_state(count)]


def _env_name(env: EnvSpec) -> str:
    """A stable name of the env: the id, or the factory's module and qualified name."""
    if isinstance(env, str):
        return env
    target = env.func if isinstance(env, functools.partial) else env
    name = getattr(target, "__qualname__", None) or type(target).__qualname__
    module = getattr(target, "__module__", None) or type(target).__module__
    return f"{module}.{name}"


def run_test_episodes(agent: MPOAgent, env: gym.Env, seeds: list[int]) -> tuple[list, list, list]:
    """Plays one deterministic episode per seed; returns (returns, lengths, final distances).

    The final distances are the last step's ``info["distance"]`` (the reaching tasks' hand-goal
    distance, m), one per episode; the list is empty for tasks without one.
    """
    rescale = ActionRescaler(env.action_space)
    returns, lengths, distances = [], [], []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        total, length, done, info = 0.0, 0, False, {}
        while not done and length < MAX_TEST_EPISODE_STEPS:
            action = agent.test_act(np.asarray(obs, np.float32)[None])[0]
            obs, reward, terminated, truncated, info = env.step(rescale(action))
            total += float(reward)
            length += 1
            done = terminated or truncated
        returns.append(total)
        lengths.append(length)
        if "distance" in info:
            distances.append(float(info["distance"]))
    return returns, lengths, distances


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return dict(mean=None, std=None, min=None, max=None)
    arr = np.asarray(values, np.float64)
    return dict(mean=float(arr.mean()), std=float(arr.std()), min=float(arr.min()), max=float(arr.max()))


def train(
    env: EnvSpec,
    config: MPOConfig | dict | None = None,
    steps: int = TrainSchedule.steps,
    seed: int = 0,
    out_dir: str | Path | None = None,
    env_kwargs: dict[str, Any] | None = None,
    test_episodes: int = TrainSchedule.test_episodes,
    epoch_steps: int = TrainSchedule.epoch_steps,
    resume: bool = True,
    checkpoint_every: int = TrainSchedule.checkpoint_every,
    verbose: bool = True,
    vector_context: str | None = None,
    run: RunContext | None = None,
) -> dict[str, Any]:
    """Trains MPO on a Gymnasium environment with a Box action space.

    Args:
        env: a Gymnasium id or a factory returning a new env (called with ``env_kwargs``).
        config: an ``MPOConfig``, a dict of overrides, or None for the paper's defaults.
        steps: total environment steps (all envs together); see ``TrainSchedule``.
        seed: root seed of every random stream (see ``AGENT``); ignored when ``run`` is given
            (its seed is used).
        out_dir: run directory, written by ``myomorph.rundir.run_in_dir`` like any runner run
            (``config.json``, ``versions.json``, ``events.jsonl``, ``metrics.csv``,
            ``checkpoint.pkl``, ``result.json``, ``lock``). A checkpoint there is resumed; a
            finished run is reported without training, or continued when ``steps`` grew.
            A directory this call made is removed again if it fails before its first
            checkpoint. None (and no ``run``) trains without writing anything.
        env_kwargs: keyword arguments for every env (training and test).
        test_episodes: deterministic test episodes at the end of every epoch.
        epoch_steps: environment steps per epoch (logging, testing, checkpointing unit).
        resume: continue from the checkpoint if there is one; False starts afresh.
        checkpoint_every: write a checkpoint every this many epochs (and at the end).
        verbose: print a progress line per epoch; without it a runner's run (``run`` given)
            prints the runner's progress line (run id, steps, rate, ETA) instead, and a run into
            ``out_dir`` prints nothing.
        vector_context: multiprocessing start method of the ``AsyncVectorEnv``.
        run: a ``RunContext`` to write through instead of ``out_dir`` (the runner's learner).

    Returns:
        Final metrics: ``test_return_mean``, ``test_return_std``, ``train_return_mean``,
        ``steps``, ``epochs``, ``wall_time``, ``env_state``.
    """
    if config is None:
        config = MPOConfig()
    elif isinstance(config, dict):
        config = MPOConfig.from_dict(config)
    schedule = TrainSchedule(
        steps=int(steps),
        epoch_steps=int(epoch_steps),
        test_episodes=int(test_episodes),
        checkpoint_every=int(checkpoint_every),
    )
    env_kwargs = dict(env_kwargs or {})
    if out_dir is None or run is not None:
        if out_dir is not None:
            raise ValueError("train: give out_dir or run, not both")
        seed_ = run.seed if run else int(seed)
        # a runner's run (``run``) shows the runner's progress line when not verbose; it never
        # grows (its steps are part of its id), so its final checkpoint keeps no replay
        return _train(
            env,
            config,
            schedule,
            seed_,
            env_kwargs,
            run,
            resume,
            verbose,
            vector_context,
            progress=run is not None,
            final_replay=False,
        )
    out_dir = Path(out_dir)
    record = dict(
        run_id=out_dir.name,
        learner="mpo",
        seed=int(seed),
        cell={},
        config=dict(env_id=_env_name(env), env_kwargs=env_kwargs, agent=config.to_dict(), **schedule.to_dict()),
        report=REPORT,
    )

    def learner(_: dict, ctx: RunContext) -> dict:
        return _train(env, config, schedule, ctx.seed, env_kwargs, ctx, resume, verbose, vector_context)

    _refuse_to_extend_without_replay(out_dir, schedule.steps)
    created = not out_dir.exists()
    try:
        return run_in_dir(out_dir, record, learner, extendable=("steps",), restart=not resume)["result"]
    except BaseException:
        if created and out_dir.is_dir() and not (out_dir / store.CHECKPOINT).exists():
            shutil.rmtree(out_dir, ignore_errors=True)  # nothing computed: leave nothing behind
        raise


def _train(
    env: EnvSpec,
    config: MPOConfig,
    schedule: TrainSchedule,
    seed: int,
    env_kwargs: dict,
    run: RunContext | None,
    resume: bool,
    verbose: bool,
    vector_context: str | None,
    progress: bool = False,
    final_replay: bool = True,
) -> dict[str, Any]:
    if config.torch_threads > 0:
        torch.set_num_threads(config.torch_threads)
    settings = dict(
        env=_env_name(env),
        env_kwargs=env_kwargs,
        seed=int(seed),
        epoch_steps=schedule.epoch_steps,
        test_episodes=schedule.test_episodes,
        agent=config.to_dict(),
    )
    checkpoint = run.load_checkpoint() if run is not None and resume else None
    if checkpoint is not None and _with_current_defaults(checkpoint["settings"]) != settings:
        raise ValueError(
            f"{run.run_dir} holds a run with other settings; use another out_dir "
            f"(stored: {checkpoint['settings']}, now: {settings})"
        )
    envs = make_vector_env(env, config.parallel, config.sequential, env_kwargs, vector_context)
    test_env = make_env(env, env_kwargs)
    try:
        return _run(
            envs,
            test_env,
            config,
            settings,
            schedule.steps,
            int(seed),
            run,
            checkpoint,
            schedule.checkpoint_every,
            verbose,
            progress,
            final_replay,
        )
    finally:
        envs.close()
        test_env.close()


def _with_current_defaults(stored: dict) -> dict:
    """Checkpointed settings with the agent config read back through ``MPOConfig``, so that a
    field added since (at its default, which keeps the old behaviour) is not a difference."""
    try:
        agent = MPOConfig.from_dict(stored["agent"]).to_dict()
    except (KeyError, TypeError, ValueError):  # a field that no longer exists: a real difference
        return stored
    return {**stored, "agent": agent}


def _run(
    envs: gym.vector.VectorEnv,
    test_env: gym.Env,
    config: MPOConfig,
    settings: dict,
    total_steps: int,
    seed: int,
    run: RunContext | None,
    checkpoint: dict | None,
    checkpoint_every: int,
    verbose: bool,
    progress: bool,
    final_replay: bool,
) -> dict[str, Any]:
    num_envs = config.num_envs
    obs_dim = int(test_env.observation_space.shape[0])
    act_dim = int(test_env.action_space.shape[0])
    agent = MPOAgent(obs_dim, act_dim, config, seed_sequence(seed, AGENT), num_envs)
    epoch_steps, test_episodes = settings["epoch_steps"], settings["test_episodes"]
    spaces = dict(
        obs_dim=obs_dim,
        act_dim=act_dim,
        action_low=np.asarray(test_env.action_space.low, np.float64),
        action_high=np.asarray(test_env.action_space.high, np.float64),
    )

    mode = config.env_state
    if mode == "auto":
        mode = "pickle" if all(envs.call("picklable")) else "reseed"
    first_seeds = int_seeds(seed, config.parallel, (TRAIN_ENVS, 0))
    packet = flatten_packet(envs.reset(seed=first_seeds)[0])
    obs = packet["obs"]
    ep_return = np.zeros(num_envs)
    ep_length = np.zeros(num_envs, np.int64)
    counters = dict(epoch=0, episodes=0, wall_time=0.0)
    last: dict[str, Any] = {}
    if checkpoint is not None:
        if checkpoint["env_state_mode"] != mode:
            raise ValueError(f"checkpoint used env_state={checkpoint['env_state_mode']!r}")
        _refuse_to_train_on_without_replay(run.run_dir, checkpoint["agent"], total_steps)
        agent.load_state_dict(checkpoint["agent"])
        counters = dict(checkpoint["counters"])
        obs, ep_return, ep_length = (checkpoint["obs"], checkpoint["ep_return"], checkpoint["ep_length"])
        if mode == "pickle":
            envs.set_attr("env_state", list(checkpoint["env_states"]))
        last = dict(checkpoint["last"])
    tb = tensorboard_writer(run.run_dir) if run is not None else None

    session_start = time.perf_counter()
    wall_time0 = counters["wall_time"]  # seconds spent in earlier sessions
    session_steps0 = agent.steps
    # The best epoch so far (for policy_best.pt); a checkpoint from before the trainer kept it
    # starts the comparison at its first epoch after this resume ("since_epoch").
    counters.setdefault("best", {"since_epoch": counters["epoch"] + 1})
    if progress and agent.steps < total_steps:
        run.progress(agent.steps, total_steps, unit="step")  # starts its clock (prints nothing)
    try:
        while agent.steps < total_steps:
            epoch = counters["epoch"]
            epoch_start = time.perf_counter()
            epoch_start_steps = agent.steps
            if mode == "reseed" and epoch > 0:
                seeds = int_seeds(seed, config.parallel, (TRAIN_ENVS, epoch))
                obs = flatten_packet(envs.reset(seed=seeds)[0])["obs"]
                agent.replay.mark_boundary()
                ep_return[:], ep_length[:] = 0.0, 0
            returns, lengths, infos = [], [], []
            epoch_end = min(total_steps, agent.steps + epoch_steps)
            while agent.steps < epoch_end:
                actions = agent.act(obs)
                packet = flatten_packet(envs.step(actions.reshape(config.parallel, config.sequential, act_dim))[0])
                info = agent.observe(
                    obs, actions, packet["next_obs"], packet["reward"], packet["terminated"], packet["truncated"]
                )
                if info is not None:
                    infos.append(info)
                ep_return += packet["reward"]
                ep_length += 1
                for i in np.flatnonzero(packet["terminated"] | packet["truncated"]):
                    returns.append(float(ep_return[i]))
                    lengths.append(int(ep_length[i]))
                    ep_return[i], ep_length[i] = 0.0, 0
                obs = packet["obs"]

            test_seeds = int_seeds(seed, test_episodes, (TEST_ENVS, epoch))
            test_returns, test_lengths, test_distances = run_test_episodes(agent, test_env, test_seeds)
            counters["epoch"] = epoch + 1
            counters["episodes"] += len(returns)
            now = time.perf_counter()
            train_stats, test_stats = _stats(returns), _stats(test_returns)
            row = dict(
                step=agent.steps,
                epoch=epoch + 1,
                time=wall_time0 + now - session_start,
                episodes=counters["episodes"],
                train_return_mean=train_stats["mean"],
                train_return_std=train_stats["std"],
                train_return_min=train_stats["min"],
                train_return_max=train_stats["max"],
                train_length_mean=float(np.mean(lengths)) if lengths else None,
                test_return_mean=test_stats["mean"],
                test_return_std=test_stats["std"],
                test_length_mean=float(np.mean(test_lengths)) if test_lengths else None,
                test_final_distance_mean=float(np.mean(test_distances)) if test_distances else None,
                updates=agent.updates,
                steps_per_second=(agent.steps - epoch_start_steps) / max(now - epoch_start, 1e-9),
            )
            if infos:
                for key in infos[0]:
                    row[key] = float(np.mean([i[key] for i in infos]))
            if run is not None and _beats(row["test_return_mean"], counters["best"]):
                counters["best"] = dict(
                    counters["best"], epoch=row["epoch"], step=row["step"], test_return_mean=row["test_return_mean"]
                )
                save_policy_file(run.run_dir / BEST_POLICY, agent, settings, spaces, trained=counters["best"])
            unknown = set(row) - set(COLUMNS)
            if unknown:
                raise KeyError(f"unknown log columns: {sorted(unknown)}")
            last = row
            if run is not None:
                # A run resumed from a log written before a column was added keeps its header.
                header = run.metrics_header or COLUMNS
                run.log_metrics({col: row.get(col) for col in COLUMNS if col in header})
            if tb is not None:
                for key, value in row.items():
                    if isinstance(value, (int, float)) and key not in ("step", "epoch"):
                        tb.add_scalar(key, value, global_step=row["step"])
                tb.flush()
            if verbose:
                rate = (agent.steps - session_steps0) / max(now - session_start, 1e-9)
                print(progress_line(row, total_steps, (total_steps - agent.steps) / rate), flush=True)
            elif progress:  # a sweep's run: the runner's line (run id, steps, rate, ETA)
                run.progress(agent.steps, total_steps, unit="step")
            done = agent.steps >= total_steps
            if run is not None and (done or counters["epoch"] % checkpoint_every == 0):
                counters["wall_time"] = row["time"]
                state = dict(
                    settings=settings,
                    env_state_mode=mode,
                    counters=dict(counters),
                    spaces=spaces,
                    last=dict(row),
                    agent=agent.state_dict(include_replay=final_replay or not done),
                    obs=np.array(obs),
                    ep_return=ep_return.copy(),
                    ep_length=ep_length.copy(),
                    env_states=(list(envs.call("get_state")) if mode == "pickle" else None),
                )
                run.save_checkpoint(state)
                save_policy_file(run.run_dir / POLICY, agent, settings, spaces)
    finally:
        if tb is not None:
            tb.close()
    return dict(
        test_return_mean=last.get("test_return_mean"),
        test_return_std=last.get("test_return_std"),
        test_final_distance_mean=last.get("test_final_distance_mean"),
        train_return_mean=last.get("train_return_mean"),
        steps=agent.steps,
        epochs=counters["epoch"],
        wall_time=last.get("time", counters["wall_time"]),
        env_state=mode,
    )


def _beats(test_return: float | None, best: dict) -> bool:
    """Whether an epoch's mean test return beats the best so far (the first finite one does;
    a tie keeps the earlier epoch)."""
    if test_return is None or not np.isfinite(test_return):
        return False
    return "test_return_mean" not in best or test_return > best["test_return_mean"]


def _refuse_to_extend_without_replay(run_dir: Path, steps: int) -> None:
    """Before a finished run is extended (its result set aside): one archived without its
    replay cannot continue, so say so while the run is still finished."""
    if not (store.has_result(run_dir) and (run_dir / store.CHECKPOINT).exists()):
        return
    if store.read_json(run_dir / store.RESULT).get("steps", 0) >= steps:
        return  # not an extension: the finished run is reported, its checkpoint is not read
    _refuse_to_train_on_without_replay(run_dir, read_checkpoint(run_dir / store.CHECKPOINT)["state"]["agent"], steps)


def _refuse_to_train_on_without_replay(run_dir: Path, agent: dict, steps: int) -> None:
    if "replay" not in agent and agent["steps"] < steps:
        raise ValueError(
            f"{run_dir}: its checkpoint was archived without the replay buffer (drop_replay), so it "
            f"cannot be trained on to {steps} steps (it holds {agent['steps']}); train a new run instead"
        )


def training_agent(state: Any) -> dict | None:
    """The agent state of an MPO training checkpoint's ``state`` (``read_checkpoint(...)["state"]``),
    or None for another learner's checkpoint."""
    agent = state.get("agent") if isinstance(state, dict) else None
    return agent if isinstance(agent, dict) and "steps" in agent else None


def drop_replay(run_dir: str | Path) -> int:
    """Rewrites a finished run's checkpoint without its replay buffer; returns the bytes saved.

    A finished training resumes from its checkpoint only to report (and to be evaluated, as
    the runner's adoption of a training does), which needs the agent but not the replay, most
    of the file (about 180 MB for an arm run at 1e6 rows). The slim file is small enough to
    archive with a results ledger under version control. The price: the run can no longer be
    extended to more steps; ``train`` refuses that with an error naming this function.
    Raises ``ValueError`` for a run that is not finished or not an MPO training.
    """
    run_dir = Path(run_dir)
    if not store.has_result(run_dir):
        raise ValueError(f"{run_dir}: not finished (no {store.RESULT}); only a finished run's replay can go")
    path = run_dir / store.CHECKPOINT
    before = path.stat().st_size
    payload = read_checkpoint(path)
    agent = training_agent(payload["state"])
    if agent is None:
        raise ValueError(f"{path}: not an MPO training checkpoint")
    if agent.pop("replay", None) is None:
        return 0
    store.atomic_write_bytes(path, pickle.dumps(payload, pickle.HIGHEST_PROTOCOL))
    return before - path.stat().st_size
