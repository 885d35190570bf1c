"""etd2 with and without the R_cav crossings located in the W-step (``locate_crossings``), side by side.

For each box of ``--sizes`` (Fig. 3 Breakage set, seed 1, h = 5 um; ``--preset``, ``--alpha``,
``--seed`` and ``--grid-spacing`` change them) one process runs, in this order: the reference (the
default at ``--reference-tol``), then for every tolerance of ``--tols`` the default, the located
variant and the located variant with the error judged against each ``--floor`` x R_cav for smaller
droplets (``error_radius_floor``; ``--floor 0`` skips it) and, with ``--distance``, the located
variant with the error judged against max(R, R_cav - R) (``error_jump_distance``), and with
``--long-step TAU ...`` that variant with the long-step rule on top (``dt_max`` 1024 s,
``long_step_time`` TAU).
``--reference-tol 0``: no reference run (a box too large for one), the errors are then against the
default at the first tolerance; ``--periodic``: periodic boxes.
Printed per run: accepted steps, attempts (accepted + rejected), wall and CPU time, cavitated
droplets, and the rms and largest error of the cavitated droplets' final radii against the
reference, and the conservation error: a markdown table (docs/validation_solver.md, "Located
crossings", has the measured one).

    python bench/located_crossings.py --sizes 60:8 100 200 --tols 1e-2 3e-3
    python bench/located_crossings.py --sizes 400 --reference-tol 1e-3 --floor 1 0.4 0.25
    python bench/located_crossings.py --sizes 60:8 100 200 400 --reference-tol 1e-3 --floor 1 --distance
    python bench/located_crossings.py --preset fig2_breakage --reference-tol 1e-3 --floor 0 --distance
    python bench/located_crossings.py --alpha 1e-6 --sizes 100:3 --reference-tol 1e-4 --floor 0 --distance
    python bench/located_crossings.py --sizes 1000 --periodic --tols 1e-2 --reference-tol 0 --floor 1 0.4
    python bench/located_crossings.py --sizes 100 200 --reference-tol 3e-4 --floor 0 --distance --long-step 2 1

A size ``L:SEED`` sets that box's seed (the 60 um box of tests/validation/test_located_crossings.py
is ``60:8``). The reference is itself ~1/3-1/10 of the tolerance's error off (tol 1e-3 against
3e-4 at 200 um: rms 3.6e-4 um), so take errors below ~3x the reference's own as unresolved.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from elastocav import get_preset
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.steppers import ExponentialRosenbrockStepper


class AttemptCounter:
    """Counts etd2's attempts (accepted and rejected) of the runs inside ``with``."""

    def __enter__(self):
        self.count, self._original = 0, ExponentialRosenbrockStepper._try

        def counted(stepper, state, dt):
            self.count += 1
            return self._original(stepper, state, dt)

        ExponentialRosenbrockStepper._try = counted
        return self

    def __exit__(self, *exc):
        ExponentialRosenbrockStepper._try = self._original


def run(params, L: float, h: float, seed: int, periodic: bool = False, **config) -> dict:
    box = Box(length=L, spacing=h, periodic=periodic)
    droplets = sample_droplets(params, L, rng=seed)
    with AttemptCounter() as attempts:
        wall, cpu = time.perf_counter(), time.process_time()
        res = simulate_droplets(
            params,
            box,
            droplets,
            t_end=params.t_final,
            save_times=[params.t_final],
            config=SolverConfig(**config),
        )
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {
        "radii": res.final_radii,
        "steps": res.diagnostics["steps"],
        "attempts": attempts.count,
        "wall": wall,
        "cpu": cpu,
        "conservation": res.diagnostics["conservation_error"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="+", default=["200"], help="L or L:SEED (um)")
    ap.add_argument("--tols", nargs="+", type=float, default=[1e-2, 3e-3])
    ap.add_argument("--reference-tol", type=float, default=3e-4)
    ap.add_argument("--grid-spacing", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--floor", nargs="+", type=float, default=[1.0], help="error_radius_floor / R_cav (0: none)"
    )
    ap.add_argument("--periodic", action="store_true", help="periodic boxes (default: no-flux)")
    ap.add_argument(
        "--distance",
        action="store_true",
        help="also the located variant with the error judged against max(R, R_cav - R)",
    )
    ap.add_argument(
        "--long-step",
        nargs="+",
        type=float,
        default=[],
        metavar="TAU",
        help="with --distance: also that variant with dt_max 1024 s and long_step_time TAU (s)",
    )
    ap.add_argument("--preset", default="fig3_breakage", help="parameter set (default Fig. 3)")
    ap.add_argument("--alpha", type=float, default=None, help="quench rate alpha instead (1/s)")
    args = ap.parse_args(argv)
    params = get_preset(args.preset)
    if args.alpha is not None:  # e.g. the slow quench of bench_validation.py: 1e-6
        params = params.replace(alpha=args.alpha)
    # load numba's compiled kernels before the first timed run
    run(params, 20.0, args.grid_spacing, 1, locate_crossings=True)
    load = os.getloadavg()
    print(
        f"`python bench/located_crossings.py {' '.join(sys.argv[1:] if argv is None else argv)}`"
        + f" ({os.cpu_count()} cores, load at start {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f});"
        f" {args.preset}"
        + ("" if args.alpha is None else f" at alpha = {args.alpha:g}")
        + f", h = {args.grid_spacing:g} um; errors of the cavitated radii against the"
        + (
            f" default at tol {args.reference_tol:g}\n"
            if args.reference_tol > 0
            else f" default at tol {args.tols[0]:g} (no reference)\n"
        )
    )
    print(
        "| L (um) | seed | run | tol | steps | attempts | wall (s) | CPU (s) | cavitated "
        "| rms error (um) | max error (um) | conservation |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for size in args.sizes:
        L, _, seed = size.partition(":")
        L, seed = float(L), int(seed) if seed else args.seed
        common = (params, L, args.grid_spacing, seed, args.periodic)
        rows = []
        if args.reference_tol > 0:
            rows.append(
                ("reference", args.reference_tol, run(*common, error_tolerance=args.reference_tol))
            )
        for tol in args.tols:
            variants = [("default", {}), ("located", {"locate_crossings": True})]
            for f in (f for f in args.floor if f > 0):
                floor = {"locate_crossings": True, "error_radius_floor": f * params.R_cav}
                variants.append((f"located, floor {f:g} R_cav", floor))
            if args.distance:
                distance = {"locate_crossings": True, "error_jump_distance": True}
                variants.append(("located, distance to R_cav", distance))
                for tau in args.long_step:  # the long-step rule on top (dt_max 2^9 x 2 s)
                    long = {**distance, "dt_max": 1024.0, "long_step_time": tau}
                    variants.append((f"located, distance, long steps tau {tau:g} s", long))
            for name, config in variants:
                rows.append((name, tol, run(*common, error_tolerance=tol, **config)))
        ref = rows[0][2]  # the reference, or the default at the first tolerance
        cavitated = ref["radii"] > params.R_cav
        for name, tol, out in rows:
            err = out["radii"][cavitated] - ref["radii"][cavitated]
            rms = float(np.sqrt(np.mean(err**2))) if err.size else 0.0
            worst = float(np.abs(err).max(initial=0.0))
            print(
                f"| {L:g} | {seed} | {name} | {tol:g} | {out['steps']} | {out['attempts']} "
                f"| {out['wall']:.1f} | {out['cpu']:.1f} | {int((out['radii'] > params.R_cav).sum())} "
                f"| {rms:.2e} | {worst:.2e} | {out['conservation']:.1e} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
