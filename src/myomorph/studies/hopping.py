"""Hopping policies under random forces (paper Fig. 10), COM-height traces and hop counts.

* :func:`rollouts`: consecutive episodes of a policy (obs -> action) on a hopping env, optionally
  under :class:`~myomorph.perturbations.RandomForces`, as one :class:`Trace` (COM height, foot
  contact, episode starts, returns, lengths, pushes).
* :func:`count_hops`: hops per episode from the foot-contact trace.
* :func:`evaluate_forces`: ``episodes`` episodes per force level sigma (the Fig. 10 grid), and a
  trace of a few episodes at each of two levels; :func:`save` / :func:`load` keep it as
  ``forces.npz``, which :mod:`myomorph.report.forces` draws.

The force grid (:data:`SIGMAS`, N m on the hip, knee and ankle hinges, p = 0.05 per control
step, each push lasting one 0.01 s control step): the paper gives its sigma_F only in the figure.
The grid spans from pushes small against the joints' working torques (the torque Biped's 600 N m,
the muscle's 479 N m per fibre pair) to pushes of that size, doubling each level: 0, 25, 50, 100,
200, 400, 800 N m. A 400 N m push on a hip for 0.01 s changes the thigh's angular velocity by
about 4 N m s / (0.3 kg m^2 + 1 armature) ~ 3 rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from myomorph.perturbations import Perturbed, RandomForces

#: the force grid (N m), see the module docstring
SIGMAS = (0.0, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0)
#: the pushed joints (prefixes of the Biped's controlled joints: both legs)
JOINTS = ("hip", "knee", "ankle")
#: probability of a push per control step (paper Suppl. D)
P_PUSH = 0.05


@dataclass
class Trace:
    """Consecutive episodes of one policy, flattened over time (control steps).

    Attributes:
        com_height: (T,) centre-of-mass height after each control step (m).
        contact: (T, 2) right and left foot on the floor (0/1).
        starts: (E,) index into the time axis where each episode begins (a reset).
        returns, lengths: (E,) per episode.
        pushes: (T,) 1 on the control steps with a random push.
        dt: control step (s).
    """

    com_height: np.ndarray
    contact: np.ndarray
    starts: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    pushes: np.ndarray
    dt: float = 0.01
    falls: list[str] = field(default_factory=list)

    def episode(self, i: int) -> slice:
        """The time slice of episode ``i``."""
        return slice(int(self.starts[i]), int(self.starts[i] + self.lengths[i]))


def make_env(
    env_id: str,
    env_kwargs: dict | None = None,
    sigma: float = 0.0,
    p: float = P_PUSH,
    joints: tuple[str, ...] = JOINTS,
    root: bool = False,
) -> gym.Env:
    """The env, wrapped with :class:`RandomForces` when ``sigma > 0``."""
    env = gym.make(env_id, **(env_kwargs or {}))
    if sigma > 0:
        env = Perturbed(env, RandomForces(p=p, sigma=float(sigma), joints=tuple(joints), root=root))
    return env


def rollouts(policy, env: gym.Env, episodes: int, seed: int = 0) -> Trace:
    """Run ``episodes`` episodes of ``policy`` (obs -> action in env units) on ``env`` (a hopping
    env, possibly :class:`Perturbed`); episode i is reset with seed ``seed + i``."""
    inner = env.unwrapped
    task, data = inner.task, inner.data
    drivers = getattr(env, "drivers", [])
    com, contact, pushes, starts, returns, lengths, falls = [], [], [], [], [], [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        starts.append(len(com))
        total, n, done = 0.0, 0, False
        info = {}
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total, n = total + float(reward), n + 1
            com.append(float(info.get("com_height", data.subtree_com[0, 2])))
            contact.append(task.foot_contact(data))
            pushes.append(float(any(np.any(d.force != 0) for d in drivers)))
            done = terminated or truncated
        returns.append(total)
        lengths.append(n)
        falls.append(str(info.get("fall", "")))
    return Trace(
        np.array(com),
        np.array(contact).reshape(-1, 2),
        np.array(starts, dtype=int),
        np.array(returns),
        np.array(lengths, dtype=int),
        np.array(pushes),
        float(inner.dt),
        falls,
    )


def count_hops(
    contact: np.ndarray, com_height: np.ndarray | None = None, min_flight: int = 3, min_rise: float = 0.01
) -> int:
    """Hops in one episode: flight phases (neither foot on the floor, ``contact`` (T, 2)) of at
    least ``min_flight`` control steps that begin after a step with ground contact and end with a
    landing (an episode that ends in the air does not count its last flight). With ``com_height``
    (T,), the COM must also rise at least ``min_rise`` m above its take-off height during the
    flight (a body tipping over with its feet briefly off the floor is no hop)."""
    contact = np.asarray(contact)
    if contact.ndim != 2 or contact.shape[1] != 2:
        raise ValueError(f"count_hops: contact must be (T, 2), got shape {contact.shape}")
    if min_flight < 1:
        raise ValueError(f"count_hops: min_flight must be >= 1, got {min_flight}")
    if com_height is not None and len(com_height) != len(contact):
        raise ValueError(f"count_hops: com_height has {len(com_height)} steps, contact {len(contact)}")
    ground = contact.any(axis=1)
    hops, takeoff, seen_ground = 0, -1, False
    for t, g in enumerate(ground):
        if g:
            if seen_ground and takeoff >= 0 and t - takeoff >= min_flight:
                rise = np.inf if com_height is None else np.max(com_height[takeoff:t]) - com_height[takeoff - 1]
                hops += int(rise >= min_rise)
            takeoff, seen_ground = -1, True
        elif seen_ground and takeoff < 0:
            takeoff = t
    return hops


def hops_per_episode(trace: Trace, min_flight: int = 3, min_rise: float = 0.01) -> np.ndarray:
    """:func:`count_hops` of each episode of a trace (with its COM heights)."""
    return np.array(
        [
            count_hops(trace.contact[trace.episode(i)], trace.com_height[trace.episode(i)], min_flight, min_rise)
            for i in range(len(trace.starts))
        ]
    )


def evaluate_forces(
    policy,
    env_id: str,
    env_kwargs: dict | None = None,
    sigmas=SIGMAS,
    episodes: int = 100,
    seed: int = 0,
    p: float = P_PUSH,
    joints: tuple[str, ...] = JOINTS,
    root: bool = False,
    trace_episodes: int = 5,
    trace_sigmas: tuple[float, ...] | None = None,
) -> dict:
    """Returns and lengths of ``episodes`` episodes per sigma (the same seeds at every level), and
    COM traces of the first ``trace_episodes`` at ``trace_sigmas`` (default: 0 and the middle of
    the grid).

    Returns:
        A dict of arrays: ``sigmas`` (S,), ``returns`` and ``lengths`` (S, episodes), ``hops``
        (S, episodes), ``relative`` (S,) mean return over the unperturbed mean (sigma 0 must be on
        the grid), and per trace k ``trace<k>_*`` (see :func:`save`).
    """
    sigmas = [float(s) for s in sigmas]
    if 0.0 not in sigmas:
        raise ValueError(f"evaluate_forces: the grid must hold sigma 0 (the reference), got {sigmas}")
    if episodes < 1:
        raise ValueError(f"evaluate_forces: episodes must be >= 1, got {episodes}")
    out = {"sigmas": np.array(sigmas), "p": np.array(p), "joints": np.array(list(joints))}
    returns, lengths, hops = [], [], []
    for sigma in sigmas:
        env = make_env(env_id, env_kwargs, sigma, p, joints, root)
        trace = rollouts(policy, env, episodes, seed)
        env.close()
        returns.append(trace.returns)
        lengths.append(trace.lengths)
        hops.append(hops_per_episode(trace))
    out["returns"], out["lengths"], out["hops"] = np.array(returns), np.array(lengths), np.array(hops)
    reference = out["returns"][sigmas.index(0.0)].mean()
    out["relative"] = out["returns"].mean(axis=1) / reference if reference != 0 else np.full(len(sigmas), np.nan)
    if trace_sigmas is None:
        trace_sigmas = (0.0, sigmas[len(sigmas) // 2])
    out["trace_sigmas"] = np.array([float(s) for s in trace_sigmas])
    for k, sigma in enumerate(trace_sigmas):
        env = make_env(env_id, env_kwargs, sigma, p, joints, root)
        trace = rollouts(policy, env, trace_episodes, seed)
        env.close()
        for key in ("com_height", "contact", "starts", "returns", "lengths", "pushes"):
            out[f"trace{k}_{key}"] = getattr(trace, key)
        out[f"trace{k}_dt"] = np.array(trace.dt)
    return out


def save(result: dict, path: str | Path) -> Path:
    """Write :func:`evaluate_forces`'s result as ``.npz`` (atomically)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **result)
    tmp.replace(path)
    return path


def load(path: str | Path) -> dict:
    """What :func:`save` wrote, as a dict of arrays."""
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def trace_of(result: dict, k: int) -> Trace:
    """Trace ``k`` of a saved result."""
    return Trace(
        *(result[f"trace{k}_{key}"] for key in ("com_height", "contact", "starts", "returns", "lengths", "pushes")),
        float(result[f"trace{k}_dt"]),
    )


def save_trace(trace: Trace, path: str | Path, **meta) -> Path:
    """Write one :class:`Trace` (and string/number metadata such as the run's name) as ``.npz``."""
    arrays = {k: getattr(trace, k) for k in ("com_height", "contact", "starts", "returns", "lengths", "pushes")}
    arrays["dt"] = np.array(trace.dt)
    arrays["falls"] = np.array(trace.falls)
    arrays.update({f"meta_{k}": np.array(v) for k, v in meta.items()})
    return save(arrays, path)


def load_trace(path: str | Path) -> tuple[Trace, dict]:
    """What :func:`save_trace` wrote: the trace and its metadata."""
    d = load(path)
    trace = Trace(
        d["com_height"],
        d["contact"],
        d["starts"],
        d["returns"],
        d["lengths"],
        d["pushes"],
        float(d["dt"]),
        [str(f) for f in d["falls"]],
    )
    return trace, {k[5:]: d[k].item() for k in d if k.startswith("meta_")}


def policy_dir(run_dir: str | Path) -> Path:
    """Where a run's trained policy lives: a runner run's ``mpo/`` folder, else the run itself."""
    run_dir = Path(run_dir)
    return run_dir / "mpo" if (run_dir / "mpo").is_dir() else run_dir


def main(argv: list[str] | None = None) -> None:
    """``python -m myomorph.studies.hopping RUN_DIR... --episodes 5 --out DIR``: play each run's
    deterministic policy for consecutive episodes (seeds 0, 1, ...), save ``DIR/<run>_trace.npz``
    and print returns, lengths and hops per episode; ``myomorph hop-traces`` draws the files."""
    import argparse

    from myomorph.rl import load_policy

    parser = argparse.ArgumentParser(description="COM-height traces and hops per episode of trained hopping runs")
    parser.add_argument("runs", nargs="+", help="run directories (myomorph run / myomorph train)")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sigma", type=float, default=0.0, help="random-force level (N m), 0 = none")
    parser.add_argument("--out", required=True, help="folder for the <run>_trace.npz files")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"{'run':<40} {'return':>9} {'length':>7} {'hops/episode':>13}  falls")
    for run in args.runs:
        policy = load_policy(policy_dir(run))
        env = make_env(policy.settings["env"], policy.settings.get("env_kwargs"), args.sigma)
        trace = rollouts(policy, env, args.episodes, args.seed)
        env.close()
        hops = hops_per_episode(trace)
        name = Path(run).name
        save_trace(
            trace,
            out / f"{name}_trace.npz",
            run=name,
            env=policy.settings["env"],
            sigma=args.sigma,
            hops=" ".join(map(str, hops)),
        )
        print(
            f"{name:<40} {trace.returns.mean():9.1f} {trace.lengths.mean():7.1f} "
            f"{' '.join(map(str, hops)):>13}  {','.join(f or '-' for f in trace.falls)}"
        )


if __name__ == "__main__":
    main()
