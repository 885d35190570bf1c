"""``elastocav figures``: regenerate the paper's figures (:mod:`elastocav.paper_figures`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from elastocav.app.options import add_progress_option
from elastocav.app.output import UsageError, check_output_dir
from elastocav.progress import progress_bar, progress_enabled
from elastocav.storage import dumps_json

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``figures`` subcommand to an ``argparse`` subparsers object and return its parser."""
    parser = subparsers.add_parser(
        "figures",
        help="regenerate the paper's figures",
        description="Regenerate the paper's figures (each from its own parameter set of the "
        "paper) into a folder.",
        allow_abbrev=False,
    )
    parser.add_argument(
        "--quick", action="store_true", help="small ensembles and grids (seconds per figure)"
    )
    parser.add_argument(
        "--only", default=None, help="comma-separated figure names, e.g. fig1,fig4 (default: all)"
    )
    parser.add_argument(
        "--out-dir",
        type=Path,
        default=Path("figures"),
        metavar="DIR",
        help="output folder (default: figures; created if its parent exists)",
    )
    parser.add_argument(
        "--experiment",
        type=Path,
        default=None,
        metavar="FILE.csv",
        help="CSV with columns E_Pa,n_per_um3: the measured n(E) for fig6 (default: illustrative)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        help="dask.distributed scheduler address (tcp://host:8786) for the 3D ensembles "
        "(default: local processes)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_progress_option(parser)
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute ``elastocav figures``; returns the exit status (0 on success)."""
    # lazy: the figure scripts load only when this subcommand runs (start-up time)
    from elastocav import __version__
    from elastocav.app.sweep import connect
    from elastocav.paper_figures import FIGURES, run_figures
    from elastocav.paper_figures.fig6 import read_experiment

    allowed = ", ".join(FIGURES)
    if args.only is None:
        names = list(FIGURES)
    else:
        names = [s.strip() for s in args.only.split(",") if s.strip()]
        if not names:
            raise UsageError(
                f"--only={args.only!r} names no figure: allowed is a comma-separated list of "
                f"{allowed} (leave --only out for all)"
            )
        unknown = [n for n in names if n not in FIGURES]
        if unknown:
            raise UsageError(f"--only: unknown figure(s) {', '.join(unknown)}; allowed: {allowed}")
    check_output_dir(args.out_dir, "--out-dir")
    if args.experiment is not None:
        try:
            read_experiment(args.experiment)
        except ValueError as err:
            raise UsageError(f"--experiment: {err}") from None
    if args.scheduler is not None:
        connect(args.scheduler).close()  # fail fast (ConnectionError) before drawing anything
    if not args.quick and len(names) > 3:
        print(
            f"elastocav figures: drawing {len(names)} figures with the paper's full ensembles "
            "takes hours on a workstation (--quick: seconds to minutes per figure)",
            file=sys.stderr,
        )
    args.out_dir.mkdir(exist_ok=True)
    drawn = {}
    progress = progress_enabled(args.progress)
    with progress_bar(len(names), description="figures", unit="figure", enabled=progress) as bar:
        for name in names:
            drawn.update(
                run_figures(
                    quick=args.quick,
                    only=[name],
                    out=args.out_dir,
                    experiment=args.experiment,
                    scheduler=args.scheduler,
                    progress=progress,
                )
            )
            bar.update()
    if args.json:
        print(
            dumps_json(
                {
                    "command": "figures",
                    "version": __version__,
                    "figures": {k: str(v) for k, v in drawn.items()},
                    "out_dir": str(args.out_dir),
                    "quick": bool(args.quick),
                    "units": {},
                }
            )
        )
    else:
        for name, path in drawn.items():
            print(f"{name}: {path}")
    return 0
