"""The options every ``elastocav`` subcommand shares (one vocabulary, issue 9 item 7).

* ``--preset NAME`` -- the paper's parameter set to start from; the default is
  :data:`DEFAULT_PRESET` (``fig2_breakage``, the README's) for every subcommand;
* one override per parameter (``--alpha``, ``--eta-over-m``, ``--E``, ...), in the package units;
* ``--law`` -- the pressure law (``breakage``, ``neo-hookean``); ``--model`` is always a solver;
* ``--rate-changes T:ALPHA,...`` -- a multi-rate cooling protocol (``960:3.11e-5,1100:1.2e-4``:
  from t = 960 s the rate is 3.11e-5 1/(s nu), from 1100 s 1.2e-4; ``none`` clears a preset's);
* ``--no-progress`` -- progress bars are on when stderr is a terminal, this silences them.

The rule for the stiffness (the same in scenes, :mod:`elastocav.app.scene`): ``E`` alone scales
the pressures the paper scales with E -- P_cav_min, P_inf and eta (through eta/m) -- by
E_new/E_old (:meth:`~elastocav.parameters.Parameters.with_stiffness`, the paper's Fig. 6A
assumption); a pressure given explicitly wins over the scaling (:func:`apply_overrides`).
"""

from __future__ import annotations

import argparse
import math

from elastocav.app.output import UsageError
from elastocav.materials import MATERIALS
from elastocav.parameters import Parameters
from elastocav.presets import PRESETS, get_preset

__all__ = [
    "DEFAULT_PRESET",
    "OVERRIDES",
    "add_parameter_options",
    "add_progress_option",
    "apply_overrides",
    "override_changes",
    "parameters_from_args",
    "parse_rate_changes",
]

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

#: The pressures that ``E`` alone scales (Parameters.with_stiffness); an explicit one wins.
STIFFNESS_SCALED = ("P_cav_min", "P_inf", "eta_over_m")


def parse_rate_changes(text: str) -> tuple[tuple[float, float], ...]:
    """``"960:3.11e-5,1100:1.2e-4"`` -> ((960.0, 3.11e-5), (1100.0, 1.2e-4)); ``"none"`` -> ()."""
    if text.strip().lower() in ("none", ""):
        return ()
    pairs = []
    for item in text.split(","):
        try:
            t, a = item.split(":")
            pairs.append((float(t), float(a)))
        except ValueError:
            raise UsageError(
                f"--rate-changes={text!r}: allowed is T:ALPHA,T:ALPHA,... (switch time in s, rate "
                "in 1/(s nu)), e.g. 960:3.11e-5,1100:1.2e-4, or 'none'"
            ) from None
    return tuple(pairs)


def add_parameter_options(parser: argparse.ArgumentParser) -> None:
    """``--preset``, ``--law``, ``--rate-changes`` and one override option per parameter."""
    group = parser.add_argument_group("parameters (package units: um, s, Pa, 1/nu)")
    group.add_argument(
        "--preset",
        default=None,
        choices=sorted(PRESETS),
        metavar="NAME",
        help=f"parameter set of the paper to start from (default: {DEFAULT_PRESET}); one of "
        + ", ".join(sorted(PRESETS)),
    )
    group.add_argument(
        "--law",
        default=None,
        choices=sorted(MATERIALS),
        help="pressure law of the matrix (default: the preset's)",
    )
    group.add_argument(
        "--E",
        type=float,
        default=None,
        help="Young's modulus in Pa; alone it scales P_cav_min, P_inf and eta with E (Fig. 6A); "
        "a pressure given explicitly wins",
    )
    for name, help_text in OVERRIDES.items():
        group.add_argument(
            "--" + name.replace("_", "-"), dest=name, type=float, default=None, help=help_text
        )
    group.add_argument(
        "--rate-changes",
        default=None,
        metavar="T:ALPHA,...",
        help="multi-rate protocol: from time T (s) the rate is ALPHA (1/(s nu)), e.g. "
        "960:3.11e-5,1100:1.2e-4; 'none' for the linear quench",
    )


def add_progress_option(parser: argparse.ArgumentParser) -> None:
    """``--no-progress``: progress bars are on when stderr is a terminal unless this is given."""
    parser.add_argument(
        "--no-progress",
        dest="progress",
        action="store_false",
        default=None,
        help="no progress bars (default: shown when stderr is a terminal)",
    )


def override_changes(args: argparse.Namespace) -> dict[str, object]:
    """The parameter changes given on the command line (E included, not yet applied)."""
    changes: dict[str, object] = {
        k: getattr(args, k) for k in ("E", *OVERRIDES) if getattr(args, k, None) is not None
    }
    for key, value in changes.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise UsageError(f"--{key.replace('_', '-')}={value}: allowed is a finite number")
    if getattr(args, "law", None) is not None:
        changes["pressure_law"] = args.law
    if getattr(args, "rate_changes", None) is not None:
        changes["rate_changes"] = parse_rate_changes(args.rate_changes)
    return changes


def apply_overrides(params: Parameters, changes: dict[str, object]) -> Parameters:
    """``params`` with ``changes`` applied by the one stiffness rule (see the module docstring).

    ``E`` in ``changes`` first scales P_cav_min, P_inf and eta/m with it; every other change,
    an explicit pressure included, is applied afterwards and so wins.
    """
    changes = dict(changes)
    if "E" in changes:
        params = params.with_stiffness(float(changes.pop("E")))
    return params.replace(**changes) if changes else params


def parameters_from_args(args: argparse.Namespace, base: Parameters | None = None) -> Parameters:
    """The preset (or ``base``) with the command line's overrides applied (validated)."""
    if base is None:
        base = get_preset(args.preset or DEFAULT_PRESET)
    return apply_overrides(base, override_changes(args))
