"""``elastocav simulate``: the 3D many-droplet solver (:mod:`elastocav.validation`) on the command line.

:mod:`elastocav.app.cli` registers it with ``add_parser(subparsers)``; ``run(args)``
returns the exit status. Example::

    elastocav simulate --model breakage --box 100 --grid-spacing 4 --seed 1 --out run.h5 --json
"""

from __future__ import annotations

import argparse
import json
import math
import os

from elastocav.app.options import add_parameter_options, parameters_from_args

__all__ = ["add_parser", "run"]

_MODEL_PRESETS = {"breakage": "fig3_breakage", "neo-hookean": "fig3_neo_hookean"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``simulate`` subcommand to an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "simulate",
        help="3D many-droplet simulation (validation solver)",
        description="Immobile droplets growing in a cooled 3D box (elastocav.validation).",
    )
    p.add_argument(
        "--model",
        choices=sorted(_MODEL_PRESETS),
        default="breakage",
        help="pressure law; parameters of the Fig. 3 preset of that model",
    )
    add_parameter_options(p, preset_help="the Fig. 3 set of --model")
    p.add_argument("--box", type=float, default=100.0, metavar="UM", help="box side L in um")
    p.add_argument("--grid-spacing", type=float, default=4.0, metavar="UM", help="h in um")
    p.add_argument("--periodic", action="store_true", help="periodic box (default: no-flux walls)")
    p.add_argument("--integrator", choices=["explicit", "fast"], default="fast")
    p.add_argument("--coupling", choices=["sphere", "point"], default="sphere")
    p.add_argument("--seed", type=int, default=None, help="seed of the droplet configuration")
    p.add_argument(
        "--t-end",
        type=float,
        default=None,
        metavar="S",
        help="end time in s (default delta_c/alpha, the end of the quench)",
    )
    p.add_argument(
        "--nucleation-rate",
        type=float,
        default=None,
        metavar="PER_S",
        help="droplets also nucleate during the run at this rate in the whole box, 1/s "
        "(the SI: 0.5); seeded by --seed",
    )
    p.add_argument(
        "--no-initial-droplets",
        action="store_true",
        help="start without droplets (the SI nucleation runs)",
    )
    p.add_argument("--out", default=None, metavar="FILE.h5", help="save the result (HDF5)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="checkpoint to FILE.h5.checkpoint and resume from it if present",
    )
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.add_argument("--json", action="store_true", help="print a summary as one JSON object")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run the ``simulate`` subcommand; returns the exit status (0: reached t_end)."""
    # lazy: the 3D solver loads only when this subcommand runs (start-up time of `elastocav --help`)
    from elastocav.validation.analysis import DropletStatistics
    from elastocav.validation.config import SolverConfig
    from elastocav.validation.droplets import sample_droplets
    from elastocav.validation.grid import Box
    from elastocav.validation.nucleation import sample_nucleation
    from elastocav.validation.simulate import simulate_droplets

    params = parameters_from_args(args, default_preset=_MODEL_PRESETS[args.model])
    box = Box(length=args.box, spacing=args.grid_spacing, periodic=args.periodic)
    droplets = sample_droplets(
        params, box.length, rng=args.seed, count=0 if args.no_initial_droplets else None
    )
    t_end = params.t_final if args.t_end is None else args.t_end
    nucleation = None
    if args.nucleation_rate is not None:
        # a seed of its own, derived from the configuration's, so --seed fixes both
        nucleation = sample_nucleation(
            params, box.length, rate=args.nucleation_rate, t_end=t_end, rng=droplets.seed + 1
        )
    checkpoint = None
    if args.resume:
        if not args.out:
            raise SystemExit("--resume needs --out FILE.h5 (the checkpoint is FILE.h5.checkpoint)")
        checkpoint = args.out + ".checkpoint"
    res = simulate_droplets(
        params,
        box,
        droplets,
        t_end=t_end,
        progress=args.progress,
        checkpoint=checkpoint,
        resume=args.resume,
        config=SolverConfig(integrator=args.integrator, coupling=args.coupling),
        nucleation=nucleation,
    )
    if args.out:
        res.save(args.out)
        if checkpoint and res.diagnostics["stop_reason"] == "t_end" and os.path.exists(checkpoint):
            os.remove(checkpoint)
    stats = DropletStatistics(params.R_cav, box.volume).compute(res.final_radii)
    d = res.diagnostics
    summary = {
        "droplets": len(res.thresholds),
        "nucleated": d["nucleated"],
        "n": stats.density,
        "cavitated": stats.count,
        "mean_radius": None if math.isnan(stats.mean_radius) else stats.mean_radius,
        "std_radius": None if math.isnan(stats.std_radius) else stats.std_radius,
        "conservation_error": d["conservation_error"],
        "steps": d["steps"],
        "wall_time": d["wall_time"],
        "seed": d["seed"],
        "stop_reason": d["stop_reason"],
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{stats.count} of {len(droplets)} droplets cavitated (n = {stats.density:.3g} um^-3), "
            f"mean R = {stats.mean_radius:.3g} um, {d['steps']} steps, {d['wall_time']:.1f} s"
        )
    return 0 if d["stop_reason"] == "t_end" else 1
