"""``elastocav density``: the SI theory's prediction (density n of cavitated droplets and what follows)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from elastocav.app.options import (
    DEFAULT_PRESET,
    add_parameter_options,
    add_progress_option,
    parameters_from_args,
)
from elastocav.app.output import bare_summary, check_output_file, json_summary
from elastocav.storage import dumps_json

__all__ = ["PLOT_SUFFIXES", "add_parser", "run"]

#: Formats of ``--plot`` (matplotlib's, by suffix).
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``density`` subcommand to an ``argparse`` subparsers object and return its parser."""
    parser = subparsers.add_parser(
        "density",
        help="SI theory: density n of cavitated droplets",
        description="The SI theory's density n of cavitated droplets, cell radius, times and final "
        "radius. Exit status 3: no droplet cavitates (n = 0).",
        allow_abbrev=False,
    )
    add_parameter_options(parser)
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object instead of a table"
    )
    parser.add_argument(
        "--plot",
        type=Path,
        default=None,
        metavar="FILE",
        help="save the profile and n(alpha) plot to this file (.png, .pdf, .svg)",
    )
    add_progress_option(parser)  # accepted everywhere; the theory is too fast for a bar
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute ``elastocav density``; returns the exit status (0 on success, 3: no cavitation)."""
    # lazy: the theory loads only when this subcommand runs (start-up time of `elastocav --help`)
    from elastocav.theory.density import NoCavitationError, predict_density
    from elastocav.theory.plots import plot_density_prediction

    check_output_file(args.plot, "--plot", suffixes=PLOT_SUFFIXES)
    params = parameters_from_args(args)
    preset = args.preset or DEFAULT_PRESET
    try:
        prediction = predict_density(params)
    except NoCavitationError as err:
        if args.json:
            bare = bare_summary("theory", params, n=0.0, R_mean=None)
            print(dumps_json(json_summary("density", bare, preset=preset, error=str(err))))
        else:
            print(f"elastocav density: {err}", file=sys.stderr)
        return 3
    plot = None if args.plot is None else plot_density_prediction(params, args.plot)
    if args.json:
        print(dumps_json(json_summary("density", prediction.summary(), preset=preset, plot=plot)))
        return 0
    rows = [
        ("density of cavitated droplets n", f"{prediction.n:.4e}", "1/um^3"),
        ("cell radius L", f"{prediction.L:.3f}", "um"),
        ("first cavitation t_cav", f"{prediction.t_cav:.1f}", "s"),
        ("last cavitation (constraint) time t_bar", f"{prediction.t_bar:.1f}", "s"),
        ("end of quench t_final", f"{prediction.t_final:.1f}", "s"),
        ("final radius R_final (Eq. 9)", f"{prediction.R_final:.3f}", "um"),
        ("final radius, V = dc/(n c_in)", f"{prediction.R_final_approx:.3f}", "um"),
        ("material in cavitated droplets", f"{prediction.material_fraction:.3f}", "of c0"),
    ]
    print(
        f"SI theory for preset {preset!r} ({params.pressure_law},"
        f" alpha={params.alpha:g}, eta/m={params.eta_over_m:g} Pa um^3, E={params.E:g} Pa)"
    )
    for label, value, unit in rows:
        print(f"  {label:<38s} {value:>12s} {unit}")
    if plot is not None:
        print(f"plot saved to {plot}")
    return 0
