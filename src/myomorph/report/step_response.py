"""The step-response figure (paper Fig. 15, extended) from ``step_response.npz``."""

from __future__ import annotations

from pathlib import Path

from myomorph.studies.step_response import load

from .figure import new_figure
from .plots import colour_for


def plot(data: Path, out: Path | None = None) -> Path:
    """Elbow torque, elbow angle and shoulder angle over time, one line per morphology.

    Args:
        data: ``step_response.npz`` (written by :func:`myomorph.studies.step_response.run`).
        out: the PNG path (default: ``step_response.png`` beside the data).
    """
    data = Path(data)
    responses = load(data)
    names = [r.morphology for r in responses]
    fig = new_figure(figsize=(14, 4), layout="constrained")
    axes = fig.subplots(1, 3)
    for r in responses:
        c = colour_for(r.morphology, names)
        axes[0].plot(r.time, r.torque[:, 1], color=c, label=f"{r.morphology} ({r.command})")
        axes[1].plot(r.time, r.angle[:, 1], color=c)
        axes[2].plot(r.time, r.angle[:, 0], color=c)
    axes[0].set(title="elbow torque", xlabel="time [s]", ylabel="torque [N m]")
    axes[1].set(title="elbow angle", xlabel="time [s]", ylabel="angle [rad]")
    axes[2].set(title="shoulder angle", xlabel="time [s]", ylabel="angle [rad]")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.axvline(responses[0].t_step, color="grey", lw=0.5, ls="--")
    fig.suptitle("ArmMuJoCo: response to a step command on the elbow (one run each, deterministic)")
    png = Path(out) if out else data.with_suffix(".png")
    fig.savefig(png, dpi=120)
    return png
