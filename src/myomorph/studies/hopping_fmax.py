"""Match the torque Biped to the muscle Biped trained at each F_max (paper Suppl. Fig. 12).

"Per joint the largest torque the trained muscle policy used becomes the torque actuator's
tau_max": the muscle sweep (``fig12_hopping_fmax``, learner ``mpo-peaks``) leaves a
``peak_torques.json`` in every run; this script reads them and writes the torque sweep's spec.

For each F_max of the muscle sweep, tau_max of a joint is the largest |joint torque| over that
F_max's runs (seeds) and evaluation episodes; the two legs' joints share the larger of their two
peaks (the torque Biped's legs are symmetric, like the muscle Biped's). The torque spec trains the
``torque`` morphology with the muscle runs' own settings (steps, schedule, agent preset, seeds:
their resolved configs, so a ``--quick`` muscle sweep gives a quick torque sweep), one grid cell
per F_max. The generated spec is named after the muscle sweep (:func:`torque_sweep_name`:
``fig12_hopping_fmax_torque``, ``fig12_hopping_fmax-quick_torque``, ...) and has no budget tables:
run it as written (the paper budget), and its sweep lands next to the muscle sweep. Usage::

    myomorph run fig12_hopping_fmax --out RUNS
    python -m myomorph.studies.hopping_fmax RUNS/fig12_hopping_fmax    # writes the spec below
    myomorph run RUNS/fig12_hopping_fmax/fig12_hopping_fmax_torque.toml --out RUNS

``myomorph reproduce`` (e.g. ``myomorph reproduce --specs fig12_hopping_fmax --budget quick``) does
all three steps: it calls :func:`write_torque_spec` once the muscle sweep has finished and runs the
generated spec into the same output root.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

#: per-run keys of the mpo-peaks learner that the torque runs (plain mpo) do not take
_PEAK_ONLY = ("peak_episodes", "peak_seed")
_LEGS = {"hip_l": "hip_r", "knee_l": "knee_r", "ankle_l": "ankle_r"}


def _f_max(config: dict) -> float:
    kwargs = (config.get("env_kwargs") or {}).get("morphology_kwargs") or {}
    if "f_max" not in kwargs:
        raise ValueError(
            "hopping_fmax: a muscle run without env_kwargs.morphology_kwargs.f_max "
            "(the fig12 spec sets it per grid cell)"
        )
    return float(kwargs["f_max"])


def _peak_runs(sweep_dir: Path) -> list[Path]:
    """The run directories with ``peak_torques.json``: those the sweep's ``sweep.json`` lists
    (a directory left from an earlier version of the spec, with other settings, does not count),
    or every subdirectory of a folder without ``sweep.json``."""
    sweep_dir = Path(sweep_dir)
    index = sweep_dir / "sweep.json"
    if index.is_file():
        runs = [sweep_dir / entry["run_id"] for entry in json.loads(index.read_text()).get("runs", [])]
    else:
        runs = [p for p in sweep_dir.iterdir() if p.is_dir()]
    return sorted(r for r in runs if (r / "peak_torques.json").is_file())


def matched_tau_max(sweep_dir: str | Path) -> dict[float, dict[str, float]]:
    """F_max -> joint -> tau_max (N m) from the sweep's ``peak_torques.json`` files (of the runs
    its ``sweep.json`` lists, where it has one).

    Raises:
        FileNotFoundError: when no run of the sweep has finished (no peak_torques.json).
    """
    peaks: dict[float, dict[str, float]] = {}
    for run in _peak_runs(Path(sweep_dir)):
        path = run / "peak_torques.json"
        config = json.loads((run / "config.json").read_text())["config"]
        f_max = _f_max(config)
        table = json.loads(path.read_text())["peak_torques"]
        joined = peaks.setdefault(f_max, {})
        for joint, tau in table.items():
            joined[joint] = max(joined.get(joint, 0.0), float(tau))
    if not peaks:
        raise FileNotFoundError(f"no run in {sweep_dir} has peak_torques.json (run fig12_hopping_fmax first)")
    for table in peaks.values():
        for left, right in _LEGS.items():
            if left in table and right in table:
                table[left] = table[right] = max(table[left], table[right])
    return dict(sorted(peaks.items()))


def _toml(value) -> str:
    """A TOML value (inline) for the plain JSON-like values of a run config."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value) if isinstance(value, int) else repr(float(value))
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"hopping_fmax: cannot write {value!r} to TOML")


def torque_sweep_name(muscle_sweep: str) -> str:
    """The name (spec and sweep directory) of the torque sweep generated from the muscle sweep
    directory named ``muscle_sweep``: ``<muscle_sweep>_torque``."""
    return f"{muscle_sweep}_torque"


def torque_spec(sweep_dir: str | Path, name: str | None = None) -> tuple[str, dict[float, list[float]]]:
    """The TOML text of the matched torque sweep, and F_max -> tau_max per joint (action order)."""
    sweep_dir = Path(sweep_dir)
    table = matched_tau_max(sweep_dir)
    runs = [json.loads((r / "config.json").read_text()) for r in _peak_runs(sweep_dir)]
    config = dict(runs[0]["config"])
    joints = list(next(iter(table.values())))
    tau = {f: [round(table[f][j], 3) for j in joints] for f in table}
    base = {
        k: v
        for k, v in config.items()
        if k not in _PEAK_ONLY and k not in ("env_kwargs", "morphology") and v is not None
    }
    base["morphology"] = "torque"
    seeds = sorted({r["seed"] for r in runs})
    name = name or torque_sweep_name(sweep_dir.name)
    lines = [
        f"# Generated by python -m myomorph.studies.hopping_fmax {sweep_dir}: the torque Biped with tau_max",
        "# per joint = the largest |joint torque| its muscle runs used, one cell per muscle F_max:",
    ]
    lines += [f"#   F_max {f:g} N -> tau_max {dict(zip(joints, tau[f]))}" for f in tau]
    lines += [
        f"name = {_toml(name)}",
        f"description = {_toml('Suppl. Fig. 12: torque Biped matched to the muscle policies per F_max')}",
        'learner = "mpo"',
        f"seeds = {_toml(seeds)}",
        "",
        "[base]",
    ]
    lines += [f"{k} = {_toml(v)}" for k, v in base.items()]
    cells = [{"morphology_kwargs": {"tau_max": tau[f]}} for f in tau]
    lines += [
        "",
        "[grid]",
        f"env_kwargs = {_toml(cells)}",
        "",
        "[report]",
        'metrics = ["test_return_mean"]',
        'x = "step"',
        'lines = "env_kwargs"',
        "",
    ]
    return "\n".join(lines), tau


def write_torque_spec(sweep_dir: str | Path, out: str | Path | None = None) -> Path:
    """Write :func:`torque_spec`'s TOML to ``out`` (default ``SWEEP_DIR/<name>.toml``); returns the path."""
    sweep_dir = Path(sweep_dir)
    text, _tau = torque_spec(sweep_dir)
    path = Path(out) if out else sweep_dir / f"{torque_sweep_name(sweep_dir.name)}.toml"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("sweep_dir", help="the muscle sweep (fig12_hopping_fmax[-quick])")
    parser.add_argument("--out", help="the spec file (default SWEEP_DIR/<spec>_torque.toml)")
    args = parser.parse_args()
    _text, tau = torque_spec(args.sweep_dir)
    out = write_torque_spec(args.sweep_dir, args.out)
    for f, values in tau.items():
        print(f"F_max {f:7g} N: tau_max " + ", ".join(f"{v:.1f}" for v in values) + " N m")
    print(f"spec: {out}\nnext: myomorph run {out} --out {Path(args.sweep_dir).parent}")
    print("largest over F_max:", np.max(list(tau.values()), axis=0).round(1).tolist())


if __name__ == "__main__":
    main()
