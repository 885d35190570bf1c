"""``elastocav figures``: regenerate the paper's figures (:mod:`elastocav.paper_figures`)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``figures`` subcommand to an ``argparse`` subparsers object and return its parser."""
    parser = subparsers.add_parser("figures", help="regenerate the paper's figures")
    parser.add_argument(
        "--quick", action="store_true", help="small ensembles and grids (seconds per figure)"
    )
    parser.add_argument("--only", default=None, help="comma-separated figure names, e.g. fig1,fig4")
    parser.add_argument(
        "--out", type=Path, default=Path("figures"), help="output folder (default: figures)"
    )
    parser.add_argument(
        "--experiment",
        type=Path,
        default=None,
        help="CSV with columns E_Pa,n_per_um3: the measured n(E) for fig6 (default: illustrative)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        help="dask.distributed scheduler address (tcp://host:8786) for the 3D ensembles "
        "(default: local processes)",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bars (default: shown when stderr is a terminal)",
    )
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute ``elastocav figures``; returns the exit status (0 on success)."""
    # lazy: the figure scripts load only when this subcommand runs (start-up time)
    from elastocav.paper_figures import run_figures

    only = [s.strip() for s in args.only.split(",") if s.strip()] if args.only else None
    figures = run_figures(
        quick=args.quick,
        only=only,
        out=args.out,
        experiment=args.experiment,
        scheduler=args.scheduler,
        progress=False if args.no_progress else None,
    )
    for name, path in figures.items():
        print(f"{name}: {path}")
    return 0
