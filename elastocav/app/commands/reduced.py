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
import json
import math
from pathlib import Path

from elastocav.app.options import DEFAULT_PRESET, add_parameter_options, parameters_from_args

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``reduced`` subcommand to an ``argparse`` subparsers object and return its parser."""
    parser = subparsers.add_parser(
        "reduced", help="radial cell model: dynamic density n of cavitated droplets, cell runs"
    )
    add_parameter_options(parser)
    parser.add_argument(
        "--n",
        type=float,
        default=None,
        help="density of cavitated droplets in 1/um^3: simulate this cell only (default: solve "
        "for the density at which one further droplet cavitates per cell)",
    )
    parser.add_argument("--n-cells", type=int, default=None, help="radial cells (default 24)")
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
        "multi-rate protocol (rate_changes) and predict their final radii",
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
        "--out", type=Path, default=None, help="save the cell run to this HDF5 file (.h5)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute ``elastocav reduced``; returns the exit status (0 on success)."""
    # lazy: the cell model loads only when this subcommand runs (start-up time of `elastocav --help`)
    from elastocav.reduced.density import DEFAULT_N_CELLS, DEFAULT_RTOL, density_dynamic_details
    from elastocav.reduced.generations import solve_generations
    from elastocav.reduced.growth import SharingRule
    from elastocav.reduced.simulate import simulate_cell
    from elastocav.reduced.state import InnerBoundary

    params = parameters_from_args(args)
    n_cells = DEFAULT_N_CELLS if args.n_cells is None else args.n_cells
    rtol = DEFAULT_RTOL if args.rtol is None else args.rtol
    inner = InnerBoundary.FIXED_AT_R_CAV if args.fixed_absorber else InnerBoundary.MOVING
    progress = not args.no_progress
    if args.out is not None and args.out.suffix not in (".h5", ".hdf5"):
        raise ValueError(f"parameter --out={str(args.out)!r}: must end in .h5 or .hdf5")
    summary: dict[str, object] = {
        "preset": args.preset or DEFAULT_PRESET,
        "inner": inner.value,
        "uptake": bool(args.uptake),
    }
    if args.n is None:
        details = density_dynamic_details(
            params, n_cells=n_cells, rtol=rtol, inner=inner, uptake=args.uptake, progress=progress
        )
        n = details.n
        summary.update(
            n=n,
            n_coarse=details.n_coarse,
            error_estimate=details.error_estimate,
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
    summary.update(
        n=n,
        L=result.L,
        n_cells=n_cells,
        rtol=rtol,
        t_cav=result.t_cav,
        R_final=float(result.R[-1]),
        t_final=float(result.times[-1]),
        max_crossings=float(result.N_max[-1]),
        balance_error=result.balance_error,
        steps=result.steps,
        wall_time=result.wall_time,
    )
    if args.generations:
        gen = solve_generations(
            params,
            n_cells=n_cells,
            rtol=rtol,
            inner=inner,
            uptake=args.uptake,
            sharing=SharingRule(args.sharing),
        )
        summary.update(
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
    if args.out is not None:
        result.save(args.out)
        summary["out"] = str(args.out)
    if args.json:
        clean = {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in summary.items()
        }
        print(json.dumps({**clean, "parameters": params.to_dict()}))
    else:
        print(
            f"reduced cell model, preset {args.preset or DEFAULT_PRESET!r} ({inner.value} absorber, "
            f"{'with' if args.uptake else 'no'} uptake by small droplets, {n_cells} cells, "
            f"rtol {rtol:g})"
        )
        for key, value in summary.items():
            if key in ("preset", "inner", "uptake", "n_cells", "rtol"):
                continue
            if isinstance(value, float):
                text = f"{value:.6g}"
            elif isinstance(value, list):
                text = ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value)
            else:
                text = str(value)
            print(f"  {key:<27s} {text}")
    return 0
