"""``elastocav reduced``: the radial cell model (:mod:`elastocav.reduced`) on the command line.

:mod:`elastocav.app.cli` registers it with ``add_parser(subparsers)``; ``run(args)`` executes
it. Without ``--n`` it solves for the dynamic density of cavitated droplets
(:func:`~elastocav.reduced.density_dynamic_details`) and then simulates the cell at that density;
with ``--n`` it simulates the cell at the given density only. ``--generations`` adds the
generations of cavitated droplets of a multi-rate protocol (:func:`~elastocav.reduced.solve_generations`)
under the keys ``generation_*`` (per generation: segment, density, density error bound, onset and
completion time, final radius), ``segment_ends``, ``cumulative_densities``, ``sharing`` and
``generations_balance_error``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from elastocav.app.interrupts import raise_if_interrupted
from elastocav.app.options import (
    DEFAULT_PRESET,
    add_parameter_options,
    add_progress_option,
    parameters_from_args,
)
from elastocav.app.output import UsageError, check_output_file, json_summary
from elastocav.storage import dumps_json

__all__ = ["MAX_N_CELLS", "add_parser", "run"]

#: Most radial cells the command accepts. Measured (Fig. 2 set, one cell run, loaded 2-core
#: machine): 24 cells 0.23 s, 1000 cells 0.57 s, 4000 cells 1.5 s, 16000 cells 18 s -- the cost grows
#: like n_cells^2 beyond a few thousand and the root search runs about 20 cells runs twice, so
#: 4000 cells (about a minute) is the largest run that finishes in reasonable time; the density
#: converges long before (bench/bench_reduced.py: 24 cells are within 1e-3).
MAX_N_CELLS = 4000


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``reduced`` subcommand to an ``argparse`` subparsers object and return its parser."""
    parser = subparsers.add_parser(
        "reduced",
        help="radial cell model: dynamic density n of cavitated droplets, cell runs",
        description="The radial cell model: the dynamic density n of cavitated droplets and a "
        "cell run at it (or at --n).",
        allow_abbrev=False,
    )
    add_parameter_options(parser)
    parser.add_argument(
        "--n",
        type=float,
        default=None,
        help="density of cavitated droplets in 1/um^3: simulate this cell only (default: solve "
        "for the density at which one further droplet cavitates per cell)",
    )
    parser.add_argument(
        "--n-cells",
        type=int,
        default=None,
        help=f"radial cells, 8 to {MAX_N_CELLS} (default 24)",
    )
    parser.add_argument(
        "--rtol", type=float, default=None, help="local time-error tolerance (default 1e-3)"
    )
    parser.add_argument(
        "--fixed-absorber",
        action="store_true",
        help="hold the absorbing radius at R_cav (the SI picture) instead of moving it with R(t)",
    )
    parser.add_argument(
        "--uptake",
        action="store_true",
        help="let the sub-cavitation droplets take up material at their mesh-held radii",
    )
    parser.add_argument(
        "--generations",
        action="store_true",
        help="also split the density into the generations that cavitate in the segments of a "
        "multi-rate protocol (--rate-changes) and predict their final radii",
    )
    parser.add_argument(
        "--sharing",
        choices=["diffusion", "volume"],
        default="diffusion",
        help="with --generations: how generations share the excess material, 'diffusion' (equal "
        "d(R^2)/dt, Eq. radial_dynamics; default) or 'volume' (equal dV/dt)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--out", type=Path, default=None, metavar="FILE.h5", help="save the cell run (HDF5)"
    )
    add_progress_option(parser)
    parser.set_defaults(func=run)
    return parser


def _check_run(result, t_end: float) -> None:
    """A cell run that did not reach its end is not a result (Ctrl-C: exit 130; else exit 1)."""
    where = f"the cell run stopped at t = {result.times[-1]:.4g} s of {t_end:.4g} s"
    if result.stop_reason == "interrupted":
        raise KeyboardInterrupt(f"interrupted: {where}; nothing written (rerun to start again)")
    if result.stop_reason != "t_end reached":
        raise RuntimeError(
            f"{where} ({result.stop_reason}); nothing written; allowed: a larger --rtol "
            "(up to 0.05)"
        )


def run(args: argparse.Namespace) -> int:
    """Execute ``elastocav reduced``; returns the exit status (0 on success)."""
    # lazy: the cell model loads only when this subcommand runs (start-up time of `elastocav --help`)
    from elastocav.progress import progress_enabled
    from elastocav.reduced.density import DEFAULT_N_CELLS, DEFAULT_RTOL, density_dynamic_details
    from elastocav.reduced.generations import solve_generations
    from elastocav.reduced.growth import SharingRule
    from elastocav.reduced.simulate import simulate_cell
    from elastocav.reduced.state import InnerBoundary

    check_output_file(args.out, "--out", suffixes=(".h5", ".hdf5"))
    n_cells = DEFAULT_N_CELLS if args.n_cells is None else args.n_cells
    if n_cells > MAX_N_CELLS:
        raise UsageError(
            f"--n-cells={n_cells}: allowed is 8 to {MAX_N_CELLS} (the cost grows like n_cells^2: "
            f"16000 cells take about 18 s per cell run, {n_cells} about "
            f"{18 * (n_cells / 16000) ** 2:.3g} s, times ~40 runs for the density)"
        )
    params = parameters_from_args(args)
    rtol = DEFAULT_RTOL if args.rtol is None else args.rtol
    inner = InnerBoundary.FIXED_AT_R_CAV if args.fixed_absorber else InnerBoundary.MOVING
    progress = progress_enabled(args.progress)
    preset = args.preset or DEFAULT_PRESET
    extra: dict[str, object] = {"inner": inner.value, "uptake": bool(args.uptake)}
    if args.n is None:
        details = density_dynamic_details(
            params, n_cells=n_cells, rtol=rtol, inner=inner, uptake=args.uptake, progress=progress
        )
        n = details.n
        extra.update(
            n_coarse=details.n_coarse,
            n_error=details.error_estimate,
            t_bind=details.t_bind,
            R_bind=details.R_bind,
        )
    else:
        n = args.n
    result = simulate_cell(
        params,
        n,
        n_cells=n_cells,
        rtol=rtol,
        inner=inner,
        uptake=args.uptake,
        progress=progress,
    )
    _check_run(result, params.t_final)
    extra.update(n_cells=n_cells, rtol=rtol, max_crossings=float(result.N_max[-1]))
    if args.generations:
        gen = solve_generations(
            params,
            n_cells=n_cells,
            rtol=rtol,
            inner=inner,
            uptake=args.uptake,
            sharing=SharingRule(args.sharing),
        )
        extra.update(
            sharing=gen.sharing,
            segment_ends=gen.segment_ends.tolist(),
            cumulative_densities=gen.cumulative_densities.tolist(),
            generation_segments=gen.segments.tolist(),
            generation_densities=gen.densities.tolist(),
            generation_density_errors=gen.density_errors.tolist(),
            generation_onset_times=gen.onset_times.tolist(),
            generation_completion_times=gen.completion_times.tolist(),
            generation_final_radii=gen.final_radii.tolist(),
            generations_balance_error=gen.balance_error,
        )
    raise_if_interrupted("interrupted; nothing written (rerun to start again)")
    if args.out is not None:
        result.save(args.out)
        extra["out"] = str(args.out)
    summary = json_summary("reduced", result.summary(), preset=preset, **extra)
    if args.json:
        print(dumps_json(summary))
        return 0
    print(
        f"reduced cell model, preset {preset!r} ({params.pressure_law}, {inner.value} "
        f"absorber, {'with' if args.uptake else 'no'} uptake by small droplets, {n_cells} cells, "
        f"rtol {rtol:g})"
    )
    skip = ("command", "version", "model", "law", "preset", "inner", "uptake", "n_cells", "rtol")
    for key, value in summary.items():
        if key in skip or key in ("units", "parameters"):
            continue
        if isinstance(value, float):
            text = f"{value:.6g}"
        elif isinstance(value, list):
            text = ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value)
        else:
            text = str(value)
        unit = summary["units"].get(key, "")
        print(f"  {key:<27s} {text} {'' if unit == '1' else unit}".rstrip())
    return 0
