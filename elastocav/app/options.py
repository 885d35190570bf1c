"""The options every ``elastocav`` subcommand shares: ``--preset`` and one override per parameter.

One vocabulary for all subcommands (issue 9, item 7): the options are declared here once and
:func:`parameters_from_args` turns them into validated :class:`~elastocav.parameters.Parameters`.
"""

from __future__ import annotations

import argparse

from elastocav.parameters import Parameters
from elastocav.presets import PRESETS, get_preset

__all__ = ["DEFAULT_PRESET", "OVERRIDES", "add_parameter_options", "parameters_from_args"]

#: The preset every subcommand starts from unless ``--preset`` says otherwise (the README's default).
DEFAULT_PRESET = "fig2_breakage"

#: CLI option -> Parameters field, for the overrides every subcommand accepts (absolute units).
OVERRIDES = {
    "alpha": "rate alpha of c_sat, 1/(s nu)",
    "eta_over_m": "eta/m, Pa um^3",
    "m": "density of nucleated droplets, 1/um^3",
    "P_cav_min": "lowest cavitation pressure, Pa",
    "P_inf": "pressure on cavitated droplets, Pa",
    "R_cav": "cavitation radius, um",
    "ell": "mesh size, um",
    "D": "diffusivity, um^2/s",
    "delta_c": "total decrease of c_sat, 1/nu",
    "c0": "initial saturation concentration, 1/nu",
    "c_in_kT": "c_in k_B T, Pa",
}


def add_parameter_options(
    parser: argparse.ArgumentParser, *, preset_help: str = DEFAULT_PRESET
) -> None:
    """``--preset`` plus one override option per parameter (used by every subcommand)."""
    parser.add_argument(
        "--preset",
        default=None,
        choices=sorted(PRESETS),
        help=f"parameter set of the paper to start from (default: {preset_help})",
    )
    parser.add_argument(
        "--E",
        type=float,
        default=None,
        help="Young's modulus in Pa; P_cav_min, P_inf and eta scale with it (Fig. 6A), "
        "explicit pressure options below are applied afterwards",
    )
    for name, help_text in OVERRIDES.items():
        parser.add_argument(
            "--" + name.replace("_", "-"), dest=name, type=float, default=None, help=help_text
        )


def parameters_from_args(
    args: argparse.Namespace, *, default_preset: str = DEFAULT_PRESET
) -> Parameters:
    """The preset (``default_preset`` if none was given) with the overrides applied (validated)."""
    params = get_preset(args.preset or default_preset)
    if args.E is not None:
        params = params.with_stiffness(args.E)
    changes = {k: getattr(args, k) for k in OVERRIDES if getattr(args, k) is not None}
    return params.replace(**changes) if changes else params
