"""Per-droplet comparison of two kernel widths (issue 10: why the polydispersity moves with s_R).

Runs the Fig. 3 scene of bench/bench_convergence.py (preset ``fig3_breakage``, ``--box`` um,
sites of ``--seed``, h = 4 um, the whole quench) at two values of ``kernel_width_radii`` (and,
optionally, of ``kernel_cutoff`` for the second run), with the radii saved at 171 times, and
prints for the cavitated droplets: the final radii of both runs, dR_i = R_i(b)/R_i(a) - 1, the
cavitation times, wall distance and nearest cavitated neighbour; the correlations of dR_i with
these; the slope of dR_i against (R_i - <R>)/<R> (the size-correlated part, which alone moves
std R / <R>); and the history of that slope.

    nice python bench/bench_convergence_kernel_width.py                  # s_R 1.5 vs 3
    nice python bench/bench_convergence_kernel_width.py --cutoff-b 1.4   # same sigma, smaller window

Findings: bench/bench_convergence.md, section "Why the polydispersity still moves with the kernel
width".
"""

from __future__ import annotations

import argparse

import numpy as np
import scipy.spatial
from bench_convergence import H_DEFAULT, PARAMS

from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets


def run(L, seed, width, cutoff, times):
    box = Box(length=L, spacing=H_DEFAULT)
    droplets = sample_droplets(PARAMS, L, rng=seed)
    config = SolverConfig(kernel_width_radii=width, kernel_cutoff=cutoff)
    res = simulate_droplets(
        PARAMS, box, droplets, t_end=PARAMS.t_final, save_times=times, config=config
    )
    return res.radii, droplets.positions


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--box", type=float, default=160.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--width-a", type=float, default=1.5)
    ap.add_argument("--width-b", type=float, default=3.0)
    ap.add_argument("--cutoff-b", type=float, default=2.0)
    args = ap.parse_args(argv)
    t = np.linspace(0.0, PARAMS.t_final, 171)
    A, pos = run(args.box, args.seed, args.width_a, 2.0, t)
    B, _ = run(args.box, args.seed, args.width_b, args.cutoff_b, t)
    Rc = PARAMS.R_cav
    idx = np.flatnonzero(A[-1] > Rc)
    print("same cavitated set:", bool(np.array_equal(A[-1] > Rc, B[-1] > Rc)), len(idx))
    ta = np.array([t[np.argmax(A[:, i] > Rc)] for i in idx])
    tb = np.array([t[np.argmax(B[:, i] > Rc)] for i in idx])
    p = pos[idx]
    wall = np.minimum(p, args.box - p).min(axis=1)
    dnn = scipy.spatial.cKDTree(p).query(p, k=2)[0][:, 1]
    Ra, Rb = A[-1, idx], B[-1, idx]
    dR = Rb / Ra - 1.0
    x = (Ra - Ra.mean()) / Ra.mean()
    print(
        f"<R> {Ra.mean():.4f} -> {Rb.mean():.4f}; std/<R> {Ra.std() / Ra.mean():.4f} -> "
        f"{Rb.std() / Rb.mean():.4f}"
    )
    print("droplet  R_a (um)  dR (%)  t_cav a / b (s)  wall (um)  d_nn (um)")
    for k in np.argsort(Ra):
        print(
            f"{idx[k]:7d}  {Ra[k]:8.3f}  {100 * dR[k]:+6.3f}  {ta[k]:6.1f} / {tb[k]:6.1f}  "
            f"{wall[k]:9.1f}  {dnn[k]:9.1f}"
        )
    for name, v in (("R_a", Ra), ("t_cav", ta), ("wall distance", wall), ("d_nn", dnn)):
        print(f"corr(dR, {name}) = {np.corrcoef(v, dR)[0, 1]:+.2f}")
    print(f"slope of dR against (R - <R>)/<R>: {np.polyfit(x, dR, 1)[0]:+.4f}")
    print("time   cavitated  mean dR (%)  slope")
    for k in range(0, len(t), 10):
        m = A[k, idx] > Rc
        if m.sum() >= 3:
            d = B[k, idx][m] / A[k, idx][m] - 1.0
            print(
                f"{t[k]:6.1f}  {m.sum():9d}  {100 * d.mean():+10.3f}  "
                f"{np.polyfit(x[m], d, 1)[0]:+.4f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
