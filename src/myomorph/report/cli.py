"""``myomorph mpc-curves``, ``robustness``, ``forces`` and ``hop-traces``: figures of finished sweeps (read only)."""

from __future__ import annotations

from pathlib import Path


def _mpc_curves(args) -> int:
    from myomorph.report.mpc import plot_sweep

    print(f"figure: {plot_sweep(args.sweep_dir, args.out, args.by)}")
    return 0


def _robustness(args) -> int:
    from myomorph.report.robustness import plot_sweep  # imports torch (through myomorph.rl)

    print(f"figure: {plot_sweep(Path(args.sweep_dir), args.out, by=args.by)}")
    return 0


def _forces(args) -> int:
    from myomorph.report.forces import plot_sweep

    out = plot_sweep(Path(args.sweep_dir), args.out, by=args.by)
    print(f"figure: {out}\ntable: {out.with_suffix('.md')}")
    return 0


def _hop_traces(args) -> int:
    from myomorph.report.hopping import plot_traces

    print(f"figure: {plot_traces(args.files, args.out)}")
    return 0


def add_cli(subparsers) -> None:
    """Add ``mpc-curves``, ``robustness`` and ``forces`` to the main CLI."""
    p = subparsers.add_parser("mpc-curves", help="cost over time of an MPC sweep's runs (Fig. 7 style)")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/mpc_cost_over_time.png)")
    p.add_argument("--by", default="morphology", help="grid axis drawn as lines")
    p.set_defaults(func=_mpc_curves)

    p = subparsers.add_parser("robustness", help="trajectory figure of a sweep's fixed-goal load evaluations")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/robustness.png)")
    p.add_argument("--by", default="morphology", help="grid axis that labels the rows")
    p.set_defaults(func=_robustness)

    p = subparsers.add_parser("forces", help="hopping under random forces (Fig. 10) from a sweep's forces.npz files")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/forces.png; forces.md beside it)")
    p.add_argument("--by", default="morphology", help="grid axis that labels the rows")
    p.set_defaults(func=_forces)

    p = subparsers.add_parser("hop-traces", help="COM-height traces of hopping runs (files of python -m myomorph.studies.hopping)")
    p.add_argument("files", nargs="+", help="<run>_trace.npz files")
    p.add_argument("--out", required=True, help="PNG path")
    p.set_defaults(func=_hop_traces)
