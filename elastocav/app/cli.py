"""The ``elastocav`` command line.

``elastocav density`` prints the SI theory's prediction (density n of cavitated droplets and what
follows from it) for a preset with optional overrides, as a table or as JSON, and can save a plot.
``elastocav reduced`` runs the radial cell model, ``elastocav simulate`` the 3D solver, and
``elastocav figures`` regenerates the paper's figures.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from elastocav.parameters import Parameters
from elastocav.presets import PRESETS, get_preset

__all__ = ["main"]

#: CLI option -> Parameters field, for the overrides every subcommand accepts (absolute units).
_OVERRIDES = {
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
    parser: argparse.ArgumentParser, *, preset_help: str = "fig2_breakage"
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
    for name, help_text in _OVERRIDES.items():
        parser.add_argument(
            "--" + name.replace("_", "-"), dest=name, type=float, default=None, help=help_text
        )


def parameters_from_args(
    args: argparse.Namespace, *, default_preset: str = "fig2_breakage"
) -> Parameters:
    """The preset (``default_preset`` if none was given) with the overrides applied (validated)."""
    params = get_preset(args.preset or default_preset)
    if args.E is not None:
        params = params.with_stiffness(args.E)
    changes = {k: getattr(args, k) for k in _OVERRIDES if getattr(args, k) is not None}
    return params.replace(**changes) if changes else params


def _density(args: argparse.Namespace) -> int:
    from elastocav.theory.density import NoCavitationError, predict_density

    params = parameters_from_args(args)
    try:
        prediction = predict_density(params)
    except NoCavitationError as err:
        if args.json:
            print(json.dumps({"n": 0.0, "error": str(err), "parameters": params.to_dict()}))
        else:
            print(f"elastocav density: {err}", file=sys.stderr)
        return 3
    if args.json:
        print(json.dumps({**prediction.as_dict(), "parameters": params.to_dict()}))
    else:
        rows = [
            ("density of cavitated droplets n", f"{prediction.n:.4e}", "1/um^3"),
            ("cell radius L", f"{prediction.L:.3f}", "um"),
            ("first cavitation t_cav", f"{prediction.t_cav:.1f}", "s"),
            ("constraint time t_bar (Eq. S bar_t)", f"{prediction.t_bar:.1f}", "s"),
            ("end of quench t_final", f"{prediction.t_final:.1f}", "s"),
            ("final radius R_final (Eq. 9)", f"{prediction.R_final:.3f}", "um"),
            ("final radius, V = dc/(n c_in)", f"{prediction.R_final_approx:.3f}", "um"),
            ("material in cavitated droplets", f"{prediction.material_fraction:.3f}", "of c0"),
        ]
        print(
            f"SI theory for preset {args.preset or 'fig2_breakage'!r}"
            f" (alpha={params.alpha:g}, eta/m={params.eta_over_m:g} Pa um^3, E={params.E:g} Pa)"
        )
        for label, value, unit in rows:
            print(f"  {label:<38s} {value:>12s} {unit}")
    if args.plot is not None:
        from elastocav.theory.plots import plot_density_prediction

        path = plot_density_prediction(params, args.plot)
        if not args.json:
            print(f"plot saved to {path}")
    return 0


def _figures(args: argparse.Namespace) -> int:
    from elastocav.paper_figures import run_figures

    only = [s.strip() for s in args.only.split(",") if s.strip()] if args.only else None
    figures = run_figures(
        quick=args.quick,
        only=only,
        out=args.out,
        experiment=args.experiment,
        scheduler=args.scheduler,
    )
    for name, path in figures.items():
        print(f"{name}: {path}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from elastocav.app.runner import Model, run_scene
    from elastocav.app.scene import SceneError, load_scene, parse_scene

    try:
        scene = (
            load_scene(args.scene)
            if args.scene is not None
            else parse_scene(DEFAULT_SCENE, name="default")
        )
        result = run_scene(scene, forced=None if args.model is None else Model(args.model))
    except SceneError as err:
        print(f"elastocav run: {err}", file=sys.stderr)
        return 2
    h5 = result.save(args.out)
    png = result.plot(args.out.with_suffix(".png"))
    summary = result.summary()
    if args.json:
        print(json.dumps({**summary, "output": str(h5), "plot": None if png is None else str(png)}))
        return 0
    print(f"scene {scene.name!r}: model {summary['model']} ({summary['reason']})")
    for key, value in summary["observables"].items():
        expected = summary["expected_errors"].get(key)
        err = (
            ""
            if key not in summary["expected_errors"]
            else (
                "  (expected error: not measured)"
                if expected is None
                else f"  (expected error {expected:.0%})"
            )
        )
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        print(f"  {key:<28s} {text:>12s}{err}")
    print(
        f"  wall time {result.wall_time:.2f} s; results in {h5}"
        + ("" if png is None else f", plot {png}")
    )
    return 0


#: The built-in scene of ``elastocav run`` without a file: the paper's Fig. 2 Breakage parameters.
DEFAULT_SCENE = {
    "preset": "fig2_breakage",
    "observables": ["density", "final_radius"],
    "accuracy": 0.3,
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``elastocav`` command."""
    parser = argparse.ArgumentParser(prog="elastocav", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    density = sub.add_parser("density", help="SI theory: density n of cavitated droplets")
    add_parameter_options(density)
    density.add_argument(
        "--json", action="store_true", help="print one JSON object instead of a table"
    )
    density.add_argument(
        "--plot", type=Path, default=None, help="save the profile and n(alpha) plot here (PNG/PDF)"
    )
    density.set_defaults(func=_density)
    from elastocav.app.commands.reduced import add_parser as add_reduced

    add_reduced(sub)
    from elastocav.app.commands.simulate import add_parser as add_simulate

    add_simulate(sub)
    run = sub.add_parser(
        "run", help="run a scene (TOML) with the cheapest model that meets its accuracy"
    )
    run.add_argument(
        "scene",
        nargs="?",
        type=Path,
        default=None,
        help="scene file (default: the built-in Fig. 2 Breakage scene)",
    )
    run.add_argument(
        "--model", choices=["theory", "reduced", "3d"], default=None, help="force a model"
    )
    run.add_argument("--json", action="store_true", help="print one JSON object")
    run.add_argument(
        "--out",
        type=Path,
        default=Path("elastocav-run.h5"),
        help="HDF5 output (default elastocav-run.h5)",
    )
    run.set_defaults(func=_run)
    figures = sub.add_parser("figures", help="regenerate the paper's figures")
    figures.add_argument(
        "--quick", action="store_true", help="small ensembles and grids (seconds per figure)"
    )
    figures.add_argument(
        "--only", default=None, help="comma-separated figure names, e.g. fig1,fig4"
    )
    figures.add_argument(
        "--out", type=Path, default=Path("figures"), help="output folder (default: figures)"
    )
    figures.add_argument(
        "--experiment",
        type=Path,
        default=None,
        help="CSV with columns E_Pa,n_per_um3: the measured n(E) for fig6 (default: illustrative)",
    )
    figures.add_argument(
        "--scheduler",
        default=None,
        help="dask.distributed scheduler address (tcp://host:8786) for the 3D ensembles "
        "(default: local processes)",
    )
    figures.set_defaults(func=_figures)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``elastocav`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as err:
        parser.exit(2, f"elastocav: error: {err}\n")
    return 1  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
