"""Suppl. Fig. 16: the MuJoCo muscle's force-length, force-velocity and passive curves.

Drawn from :mod:`myomorph.morphologies.curves` (the project's own curve functions, tested equal to
MuJoCo's engine): both families, ``engine`` (MuJoCo's ``mju_muscleGain`` / ``mju_muscleBias``, the
native muscle) and ``flv`` (the FLV.m curves of the paper's released code), at MuJoCo's default
shape parameters (lmin 0.5, lmax 1.6, fvmax 1.2, fpmax 1.3) unless given.
``myomorph muscle-curves --out PATH`` writes it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from myomorph.morphologies.curves import force_length, force_passive, force_velocity
from myomorph.report.figure import new_figure


def curve_data(
    lmin: float = 0.5, lmax: float = 1.6, fvmax: float = 1.2, fpmax: float = 1.3, n: int = 401
) -> dict[str, np.ndarray]:
    """The plotted samples: ``L``, ``V`` and ``fl_<family>``, ``fp_<family>``, ``fv``."""
    L = np.linspace(0.3, 1.9, n)
    V = np.linspace(-1.2, 1.0, n)
    out = {"L": L, "V": V, "fv": force_velocity(V, fvmax)}
    for family in ("engine", "flv"):
        out[f"fl_{family}"] = force_length(L, lmin, lmax, family)
        out[f"fp_{family}"] = force_passive(L, lmax, fpmax, family)
    return out


def plot_muscle_curves(out: str | Path, **shape) -> Path:
    """Write the three-panel figure (FL, FP against L; FV against V) to ``out`` (PNG)."""
    d = curve_data(**shape)
    fig = new_figure(figsize=(10, 3.2), constrained_layout=True)
    ax_fl, ax_fv, ax_fp = fig.subplots(1, 3)
    for family, style in (("engine", "-"), ("flv", "--")):
        label = "engine (native muscle)" if family == "engine" else "FLV.m (released code)"
        ax_fl.plot(d["L"], d[f"fl_{family}"], style, color="tab:red", label=label)
        ax_fp.plot(d["L"], d[f"fp_{family}"], style, color="tab:blue", label=label)
    ax_fv.plot(d["V"], d["fv"], color="tab:green")
    ax_fl.set(xlabel="normalised length L", ylabel="FL", title="force-length")
    ax_fv.set(xlabel="normalised velocity V (shortening < 0)", ylabel="FV", title="force-velocity")
    ax_fp.set(xlabel="normalised length L", ylabel="FP", title="passive force")
    ax_fl.legend(fontsize=7)
    ax_fp.legend(fontsize=7)
    for ax in (ax_fl, ax_fv, ax_fp):
        ax.grid(alpha=0.3)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    return out


__all__ = ["curve_data", "plot_muscle_curves"]
