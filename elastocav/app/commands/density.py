"""``elastocav density``: a density model's prediction (density n of cavitated droplets and what follows).

``--density-model`` picks the model (:data:`elastocav.theory.DENSITY_MODELS`; default the SI theory).
"""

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
        help="density n of cavitated droplets (SI theory or another density model)",
        description="A density model's (default: the SI theory's) density n of cavitated "
        "droplets, cell radius, times and final radius. Exit status 3: no droplet cavitates (n = 0).",
        allow_abbrev=False,
    )
    add_parameter_options(parser)
    parser.add_argument(
        "--density-model",
        default="si",
        metavar="NAME",
        # no argparse choices: the names live in elastocav.theory.DENSITY_MODELS, which loads
        # lazily; an unknown name is refused by predict_density (exit 2, naming the allowed ones)
        help="density model (elastocav.theory.DENSITY_MODELS): 'si' the paper's SI theory "
        "(default), 'absorber' the self-consistency around the grown absorber, calibrated against "
        "the 3D reference ensemble, 'free_growth' the same with the absorber from diffusion-limited "
        "growth over the cavitation window (no fitted constant in n; docs/beyond_si_theory.md)",
    )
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
    from elastocav.theory import NoCavitationError, predict_density
    from elastocav.theory.plots import plot_density_prediction

    check_output_file(args.plot, "--plot", suffixes=PLOT_SUFFIXES)
    params = parameters_from_args(args)
    preset = args.preset or DEFAULT_PRESET
    try:
        prediction = predict_density(params, model=args.density_model)
    except NoCavitationError as err:
        if args.json:
            bare = bare_summary("theory", params, n=0.0, R_mean=None)
            print(
                dumps_json(
                    json_summary(
                        "density",
                        bare,
                        preset=preset,
                        density_model=args.density_model,
                        error=str(err),
                    )
                )
            )
        else:
            print(f"elastocav density: {err}", file=sys.stderr)
        return 3
    plot = None if args.plot is None else plot_density_prediction(params, args.plot)
    if args.json:
        summary = prediction.summary()
        print(
            dumps_json(
                json_summary(
                    "density", summary, preset=preset, density_model=args.density_model, plot=plot
                )
            )
        )
        return 0
    final_eq = "Eq. 9" if args.density_model == "si" else "Eq. A4, material balance"
    rows = [
        ("density of cavitated droplets n", f"{prediction.n:.4e}", "1/um^3"),
        ("cell radius L", f"{prediction.L:.3f}", "um"),
        ("first cavitation t_cav", f"{prediction.t_cav:.1f}", "s"),
        ("last cavitation (constraint) time t_bar", f"{prediction.t_bar:.1f}", "s"),
        ("end of quench t_final", f"{prediction.t_final:.1f}", "s"),
        (f"final radius R_final ({final_eq})", f"{prediction.R_final:.3f}", "um"),
        ("final radius, V = dc/(n c_in)", f"{prediction.R_final_approx:.3f}", "um"),
        ("material in cavitated droplets", f"{prediction.material_fraction:.3f}", "of c0"),
    ]
    if prediction.polydispersity is not None:
        # free_growth and cell predict it (Eqs. A5e-A5p); absorber carries the constant its Eq. A5
        # assumes
        how = "Eq. A5p" if args.density_model in ("free_growth", "cell") else "assumed"
        rows.append((f"polydispersity std R/<R> ({how})", f"{prediction.polydispersity:.3f}", "1"))
    title = "SI theory" if args.density_model == "si" else f"density model {args.density_model!r}"
    print(
        f"{title} for preset {preset!r} ({params.pressure_law},"
        f" alpha={params.alpha:g}, eta/m={params.eta_over_m:g} Pa um^3, E={params.E:g} Pa)"
    )
    for label, value, unit in rows:
        print(f"  {label:<38s} {value:>12s} {unit}")
    if plot is not None:
        print(f"plot saved to {plot}")
    return 0
