"""``myomorph mpc-curves``, ``squat-force``, ``robustness``, ``forces``, ``hop-traces``, ``muscle-curves`` and
``hpo-report``, ``rl-solve``: figures of finished sweeps and saved files (read only)."""

from __future__ import annotations

from pathlib import Path


def _mpc_curves(args) -> int:
    from myomorph.report.mpc import plot_sweep

    print(f"figure: {plot_sweep(args.sweep_dir, args.out, args.by)}")
    return 0


def _squat_force(args) -> int:
    from myomorph.report.squat_force import plot_sweep

    print(f"figure: {plot_sweep(args.sweep_dir, args.out, args.by)}")
    return 0


def _robustness(args) -> int:
    from myomorph.report.robustness import plot_sweep  # imports torch (through myomorph.rl)

    print(f"figure: {plot_sweep(Path(args.sweep_dir), args.out, by=args.by, goals=args.goals)}")
    return 0


def _muscle_curves(args) -> int:
    from myomorph.report.muscle_curves import plot_muscle_curves

    print(f"figure: {plot_muscle_curves(args.out)}")
    return 0


def _hpo_report(args) -> int:
    from myomorph.report.hpo import plot_hpo

    try:
        paths = plot_hpo(args.search_dir, args.out, tuple(args.iterations))
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}")
        return 2
    for path in paths:
        print(f"figure: {path}")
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


def _rl_solve(args) -> int:
    from myomorph.report.rl_solve import SOLVED_DISTANCE, solve_table

    distance = SOLVED_DISTANCE if args.distance is None else args.distance
    try:
        print("\n".join(solve_table(args.sweep_dir, distance, at_bound=args.at_bound)))
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}")
        return 2
    return 0


def add_cli(subparsers) -> None:
    """Add the figure commands of this module to the main CLI."""
    p = subparsers.add_parser("mpc-curves", help="cost over time of an MPC sweep's runs (Fig. 7 style)")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/mpc_cost_over_time.png)")
    p.add_argument("--by", default="morphology", help="grid axis drawn as lines")
    p.set_defaults(func=_mpc_curves)

    p = subparsers.add_parser("squat-force", help="hip height and cost over time of a hip-force MPC sweep (Fig. 9)")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/squat_hip_force.png)")
    p.add_argument("--by", default="morphology", help="grid axis drawn as lines")
    p.set_defaults(func=_squat_force)

    p = subparsers.add_parser("robustness", help="trajectory figure of a sweep's fixed-goal load evaluations")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/robustness.png)")
    p.add_argument("--by", default="morphology", help="grid axis that labels the rows")
    p.add_argument(
        "--goals",
        type=int,
        default=3,
        metavar="N",
        help="how many of the fixed goals to draw (default 3, as the paper; the runs "
        "evaluate robustness_goals of them)",
    )
    p.set_defaults(func=_robustness)

    p = subparsers.add_parser("muscle-curves", help="the MuJoCo muscle's FL / FV / FP curves (Suppl. Fig. 16)")
    p.add_argument("--out", default="muscle_curves.png", help="PNG path (default muscle_curves.png)")
    p.set_defaults(func=_muscle_curves)

    p = subparsers.add_parser("hpo-report", help="histograms and radar plots of a CEM search (Fig. 6, Suppl. Fig. 14)")
    p.add_argument("search_dir", help="the search's directory (holds hpo.json)")
    p.add_argument("--out", default=None, help="folder (default SEARCH_DIR/report)")
    p.add_argument("--iterations", type=int, nargs="+", default=[1, 2, 7], help="iterations shown (1-based)")
    p.set_defaults(func=_hpo_report)

    p = subparsers.add_parser("forces", help="hopping under random forces (Fig. 10) from a sweep's forces.npz files")
    p.add_argument("sweep_dir")
    p.add_argument("--out", help="PNG path (default SWEEP_DIR/report/forces.png; forces.md beside it)")
    p.add_argument("--by", default="morphology", help="grid axis that labels the rows")
    p.set_defaults(func=_forces)

    p = subparsers.add_parser(
        "hop-traces", help="COM-height traces of hopping runs (files of python -m myomorph.studies.hopping)"
    )
    p.add_argument("files", nargs="+", help="<run>_trace.npz files")
    p.add_argument("--out", required=True, help="PNG path")
    p.set_defaults(func=_hop_traces)

    p = subparsers.add_parser(
        "rl-solve", help="when each reaching run of a sweep first got its hand within a distance of the goal"
    )
    p.add_argument("sweep_dir", help="a sweep of reaching runs (or one run's directory)")
    p.add_argument(
        "--distance",
        type=float,
        default=None,
        help="solved below this mean final distance (m, default myomorph.report.rl_solve.SOLVED_DISTANCE, 0.02)",
    )
    p.add_argument(
        "--at-bound",
        action="store_true",
        help="also play each run's last policy and give the share of its greedy actions at a bound (a saturated policy)",
    )
    p.set_defaults(func=_rl_solve)
