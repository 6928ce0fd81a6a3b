"""Each morphology's response to a step command on the arm's elbow (paper Fig. 15, extended).

At ``t_step`` the action jumps from rest to a step command on the elbow and is held; every other
control stays at rest. The commands are of similar size in each morphology's own units:

* torque, lowpass-fast, lowpass-slow: u_elbow = 0.5 (half the maximum torque);
* pd: a target elbow angle of 1.0 rad;
* muscle: stimulation 0.5 of the elbow muscle that pulls toward positive angles.

The summary table reports, per morphology, the peak elbow torque, the time to reach 63 % of that
peak after the step (the time constant of a first-order response), the elbow angle 0.5 s after the
step and at the end, and the peak overshoot beyond the final angle.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from myomorph.envs import make_env
from myomorph.morphologies.torque import PD

MORPHOLOGIES = ("torque", "pd", "lowpass-fast", "lowpass-slow", "muscle")
PD_TARGET = 1.0  # rad


@dataclass
class Response:
    """The recorded response of one morphology."""

    morphology: str
    command: str
    time: np.ndarray
    angle: np.ndarray  # (steps, joints)
    torque: np.ndarray  # (steps, joints)
    t_step: float

    def summary(self) -> dict[str, float | str]:
        after = self.time >= self.t_step
        tau = self.torque[after, 1]
        peak = float(tau[np.argmax(np.abs(tau))])
        reached = np.nonzero(np.abs(tau) >= 0.63 * abs(peak))[0]
        t63 = float(self.time[after][reached[0]] - self.t_step) if reached.size else float("nan")
        q = self.angle[after, 1]
        final = float(q[-1])
        i_half = int(np.searchsorted(self.time[after], self.t_step + 0.5))
        overshoot = float(np.max(np.abs(q)) - abs(final)) if final else 0.0
        return {
            "morphology": self.morphology,
            "command": self.command,
            "peak_torque_Nm": peak,
            "t63_torque_ms": 1000 * t63,
            "elbow_at_0.5s_rad": float(q[min(i_half, q.size - 1)]),
            "elbow_final_rad": final,
            "overshoot_rad": max(overshoot, 0.0),
        }


def _step_action(env, morphology: str) -> tuple[np.ndarray, str]:
    action = np.zeros(env.action_space.shape)
    if morphology == "pd":
        assert isinstance(env.morphology, PD)
        lo, hi = env.model.jnt_range[env.model.joint("elbow").id]
        action[1] = (PD_TARGET - 0.5 * (lo + hi)) / (0.5 * (hi - lo))
        return action, f"target elbow {PD_TARGET:.1f} rad"
    if morphology == "muscle":
        action[3] = 0.5  # elbow_pos
        return action, "elbow_pos stimulation 0.5"
    action[1] = 0.5
    return action, "u_elbow 0.5"


def record(morphology: str, duration: float = 2.0, t_step: float = 0.1, **env_kwargs) -> Response:
    """Simulate one morphology's step response on the arm (no joint-velocity noise)."""
    env = make_env("ArmReachPrecise", morphology, task_kwargs={"qvel_noise": 0.0}, **env_kwargs)
    env.reset(seed=0)
    rest = np.zeros(env.action_space.shape)
    step, command = _step_action(env, morphology)
    n = int(round(duration / env.dt))
    time, angle, torque = np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2))
    for k in range(n):
        _, _, _, _, info = env.step(step if k * env.dt >= t_step else rest)
        time[k] = env.data.time
        angle[k] = env.data.qpos[:2]
        torque[k] = info["actuator"]["joint_torque"]
    return Response(morphology, command, time, angle, torque, t_step)


def save(responses: list[Response], path: Path) -> Path:
    """The responses into one ``.npz`` (keys ``<i>_<field>``, ``morphologies``, ``commands``)."""
    arrays = {
        "morphologies": np.array([r.morphology for r in responses]),
        "commands": np.array([r.command for r in responses]),
        "t_step": np.array([r.t_step for r in responses]),
    }
    for i, r in enumerate(responses):
        for key in ("time", "angle", "torque"):
            arrays[f"{i}_{key}"] = getattr(r, key)
    np.savez(path, **arrays)
    return Path(path)


def load(path: Path) -> list[Response]:
    """What :func:`save` wrote."""
    data = np.load(path)
    return [
        Response(str(m), str(c), data[f"{i}_time"], data[f"{i}_angle"], data[f"{i}_torque"], float(data["t_step"][i]))
        for i, (m, c) in enumerate(zip(data["morphologies"], data["commands"]))
    ]


def run(
    out_dir: Path, morphologies=MORPHOLOGIES, duration: float = 2.0, progress=None
) -> tuple[Path, Path, list[dict]]:
    """Record every morphology, write ``step_response.npz`` (the responses, which
    :func:`myomorph.report.step_response.plot` draws) and ``step_response.md`` (the table).

    Returns:
        The data path, the table path and the summary rows.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    responses = []
    for i, morph in enumerate(morphologies):
        responses.append(record(morph, duration))
        if progress:
            progress(i + 1, len(morphologies), morph)
    data = save(responses, out_dir / "step_response.npz")
    rows = [r.summary() for r in responses]
    md = out_dir / "step_response.md"
    md.write_text(format_table(rows) + "\n")
    return data, md, rows


def format_table(rows: list[dict]) -> str:
    """A Markdown table of summary rows."""
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for row in rows:
        cells = [f"{v:.3f}" if isinstance(v, float) else str(v) for v in row.values()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
