"""``elastocav simulate``: the 3D many-droplet solver (:mod:`elastocav.validation`) on the command line.

:mod:`elastocav.app.cli` registers it with ``add_parser(subparsers)``; ``run(args)`` returns the
exit status. Example::

    elastocav simulate --law breakage --box 100 --grid-spacing 4 --seed 1 --out run.h5 --json

Before anything is allocated the run's memory (:func:`elastocav.validation.budget.estimate_memory`)
is compared with the machine's and its number of steps bounded from below; a run that cannot fit
or finish is refused with the estimate. With ``--out FILE.h5`` the run checkpoints to
``FILE.h5.checkpoint``; an interrupted run (Ctrl-C) writes nothing to ``FILE.h5`` and resumes with
the same command plus ``--resume``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from elastocav.app import interrupts
from elastocav.app.options import (
    DEFAULT_PRESET,
    add_parameter_options,
    add_progress_option,
    parameters_from_args,
)
from elastocav.app.output import UsageError, check_output_file, json_summary
from elastocav.storage import dumps_json

__all__ = ["MAX_STEPS", "add_parser", "available_memory", "run"]

#: Most time steps a command-line run may need (a lower bound on them is checked before the run):
#: a default 100 um run takes about 1000 steps, so this is a thousand such runs.
MAX_STEPS = 1_000_000


def available_memory() -> tuple[float, float]:
    """(available, total) memory of the machine in bytes (Linux /proc/meminfo, else sysconf)."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024, float(total)
    except OSError:
        pass
    return float(total), float(total)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``simulate`` subcommand to an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "simulate",
        help="3D many-droplet simulation (validation solver)",
        description="Immobile droplets growing in a cooled 3D box (elastocav.validation). "
        "Exit status 130 after Ctrl-C (resume with --resume), 1 if the run did not reach t_end.",
        allow_abbrev=False,
    )
    add_parameter_options(p)
    p.add_argument("--box", type=float, default=100.0, metavar="UM", help="box side L in um")
    p.add_argument("--grid-spacing", type=float, default=4.0, metavar="UM", help="h in um")
    p.add_argument("--periodic", action="store_true", help="periodic box (default: no-flux walls)")
    p.add_argument(
        "--integrator",
        default=None,
        help="time integrator, e.g. fast or explicit (default: the solver's choice for the coupling)",
    )
    p.add_argument(
        "--coupling",
        default=None,
        help="droplet-field coupling, e.g. sphere or point (default: sphere)",
    )
    p.add_argument(
        "--error-tolerance",
        type=float,
        default=None,
        metavar="TOL",
        help="etd2's step error tolerance (default 1e-2)",
    )
    p.add_argument(
        "--locate-crossings",
        action="store_true",
        help="etd2: locate each droplet's crossing of R_cav inside its step instead of rejecting "
        "steps down to it (fewer steps; docs/validation_solver.md, 'Located crossings')",
    )
    p.add_argument(
        "--error-jump-distance",
        action="store_true",
        help="etd2: judge the step error of a droplet below R_cav against its distance to R_cav "
        "(max(R, R_cav - R)); with --locate-crossings --error-tolerance 3e-3 fewer steps and "
        "smaller errors than the default (measured on 60-400 um Fig. 3 boxes)",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of the droplet configuration")
    p.add_argument(
        "--t-end",
        type=float,
        default=None,
        metavar="S",
        help="end time in s (default t_final, the end of the quench)",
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
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="FILE.h5",
        help="save the result (HDF5); the run checkpoints to FILE.h5.checkpoint",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue from FILE.h5.checkpoint of an interrupted run with the same settings "
        "(if there is one; else start)",
    )
    add_progress_option(p)
    p.add_argument("--json", action="store_true", help="print a summary as one JSON object")
    p.set_defaults(func=run)
    return p


def _check_budget(args, params, t_end: float, *, explicit: bool) -> None:
    """Refuse a run that would not fit in memory or not finish, before allocating anything."""
    from elastocav.validation.budget import estimate_memory, minimum_steps  # lazy: as in run()

    need = estimate_memory(
        params,
        args.box,
        args.grid_spacing,
        t_end=t_end,
        nucleation_rate=args.nucleation_rate,
        initial_droplets=not args.no_initial_droplets,
    )
    available, total = available_memory()
    if need > available:
        cells = args.box / args.grid_spacing
        raise UsageError(
            f"--box={args.box:g} um, --grid-spacing={args.grid_spacing:g} um"
            + (
                ""
                if args.nucleation_rate is None
                else f", --nucleation-rate={args.nucleation_rate:g}/s"
            )
            + f": the run needs about {need / 2**30:.3g} GiB ({cells:.3g}^3 cells"
            f"{'' if args.nucleation_rate is None else f', {args.nucleation_rate * t_end:.3g} nucleated droplets'}), "
            f"this machine has {available / 2**30:.3g} GiB available of {total / 2**30:.3g} GiB; "
            "allowed: a smaller box, a coarser grid or a lower rate"
        )
    steps = minimum_steps(params, args.grid_spacing, t_end=t_end, explicit=explicit)
    if steps > MAX_STEPS:
        raise UsageError(
            f"--t-end={t_end:g} s: the run needs at least {steps:.3g} time steps (allowed: at most "
            f"{MAX_STEPS:.0e}; the quench ends at t_final = {params.t_final:.4g} s, after it "
            "nothing grows but the run still steps)"
        )


def run(args: argparse.Namespace) -> int:
    """Run the ``simulate`` subcommand; returns the exit status (0: reached t_end)."""
    # lazy: the 3D solver loads only when this subcommand runs (start-up time of `elastocav --help`)
    from elastocav.progress import progress_enabled
    from elastocav.validation import (
        Box,
        Coupling,
        Integrator,
        SolverConfig,
        sample_droplets,
        sample_nucleation,
        simulate_droplets,
    )

    check_output_file(args.out, "--out", suffixes=(".h5", ".hdf5"))
    if args.resume and args.out is None:
        raise UsageError("--resume needs --out FILE.h5 (the checkpoint is FILE.h5.checkpoint)")
    settings = {}
    for option, value, enum in (
        ("--integrator", args.integrator, Integrator),
        ("--coupling", args.coupling, Coupling),
    ):
        if value is not None and value not in [e.value for e in enum]:
            allowed = ", ".join(e.value for e in enum)
            raise UsageError(f"{option}={value!r}: allowed are {allowed}")
        if value is not None:
            settings[option.strip("-")] = value
    tol = args.error_tolerance
    if tol is not None:
        if not (math.isfinite(tol) and tol > 0):
            raise UsageError(f"--error-tolerance={tol!r}: allowed is a finite number > 0")
        settings["error_tolerance"] = tol
    settings["locate_crossings"] = args.locate_crossings
    settings["error_jump_distance"] = args.error_jump_distance
    config = SolverConfig(**settings)
    params = parameters_from_args(args)
    box = Box(length=args.box, spacing=args.grid_spacing, periodic=args.periodic)
    t_end = params.t_final if args.t_end is None else args.t_end
    if not t_end > 0:
        raise UsageError(f"--t-end={t_end:g}: allowed is a time > 0 s")
    _check_budget(args, params, t_end, explicit=config.integrator is Integrator.EXPLICIT)
    droplets = sample_droplets(
        params, box.length, rng=args.seed, count=0 if args.no_initial_droplets else None
    )
    nucleation = None
    if args.nucleation_rate is not None:
        # a seed of its own, derived from the configuration's, so --seed fixes both
        nucleation = sample_nucleation(
            params, box.length, rate=args.nucleation_rate, t_end=t_end, rng=droplets.seed + 1
        )
    checkpoint = None if args.out is None else str(args.out) + ".checkpoint"
    if args.resume and os.path.exists(checkpoint) and args.seed is None:
        raise UsageError("--resume needs the --seed of the interrupted run (see its message)")
    res = simulate_droplets(
        params,
        box,
        droplets,
        t_end=t_end,
        progress=progress_enabled(args.progress),
        checkpoint=checkpoint,
        resume=args.resume,
        config=config,
        nucleation=nucleation,
    )
    d = res.diagnostics
    if d["stop_reason"] == "interrupted" or interrupts.interrupted():
        where = f"interrupted at t = {d['t']:.1f} of {t_end:.1f} s"
        if checkpoint is None:
            raise KeyboardInterrupt(f"{where}; nothing written (give --out FILE.h5 to resume)")
        raise KeyboardInterrupt(
            f"{where}; nothing written to {args.out}, the state is in {checkpoint}: resume with "
            f"the same command plus --resume --seed {droplets.seed}"
        )
    if d["stop_reason"] != "t_end" or interrupts.interrupted():
        raise RuntimeError(
            f"the run stopped at t = {d['t']:.4g} of {t_end:.4g} s ({d['stop_reason']}); "
            "nothing written"
        )
    if args.out is not None:
        res.save(args.out)
        if os.path.exists(checkpoint):
            os.remove(checkpoint)
    summary = json_summary(
        "simulate",
        res.summary(),
        preset=args.preset or DEFAULT_PRESET,
        t_end=t_end,
        out=None if args.out is None else str(args.out),
    )
    if args.json:
        print(dumps_json(summary))
    else:
        print(
            f"{summary['cavitated']} of {summary['droplets']} droplets cavitated "
            f"(n = {summary['n']:.3g} um^-3), mean R = {summary['R_mean'] or math.nan:.3g} um, "
            f"{d['steps']} steps, {d['wall_time']:.1f} s"
            + ("" if args.out is None else f"; saved to {args.out}"),
            file=sys.stdout,
        )
    return 0
