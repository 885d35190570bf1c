r"""Fast path of the cell model's density and final radius (issue 11: milliseconds per density).

The same model and the same numerical method as :func:`~elastocav.reduced.simulate_cell` and
:func:`~elastocav.reduced.solve_density_dynamic` (moving inner boundary, droplet held by the mesh
until it cavitates; without the uptake by sub-cavitation droplets, the defaults the scene runner
uses, or with it, ``uptake=True``, which the density model ``"cell"`` takes,
:mod:`elastocav.reduced.calibrated`):

* the field step of :func:`~elastocav.reduced.dynamics.solve_field_step` (finite volumes on the
  moving geometric grid, variable-step BDF2 / backward Euler, Eq. [dilute_field_dynamics]) is one
  compiled kernel, :func:`field_step` (numba; without numba the same loops run in Python), with
  the grid, the shell volumes, the tridiagonal factorisation (Thomas; the matrix is an M-matrix,
  so no pivoting is needed) and the step of iterative refinement inside it;
* the time loop and the secant iterations on the droplet radius are those of
  :mod:`~elastocav.reduced.loop` and :mod:`~elastocav.reduced.stepper`, compiled too
  (:func:`_run_kernel`, :func:`_step_kernel`), without the observers and state objects: a cell run
  is one call. The law's pressure on the droplet (Eq. [Phi_eq]) is the kernel's formula of the
  Breakage or the Neo-Hookean law (:func:`_pressure`; a law the kernels do not know,
  :func:`compiled_law`, has each cell run by :func:`~elastocav.reduced.simulate_cell` instead: the
  same root search and answers, at the standard path's seconds per density), the crossing count
  (Eq. [Cummulative_distribution]) that of uniform thresholds (:func:`_crossings`). Until
  2026-12-22 the loop and the secant ran in Python and took two thirds of a density's time;
  compiled, every one of 82 densities (the ensemble and the Fig. 2/3 sets, with and without the
  uptake) takes the same steps, rejections and runs, with n and R within 2e-8, and the median time
  fell from 83 to 9.6 ms, the worst from 198 to 32 ms (the same script before and after the
  change, on the same machine at load 2, with the Newton start below; ``bench/bench_reduced.md``
  has the fast path against the standard one, side by side);
* with the uptake, the field step's nonlinear system (the cells hold c + h(c), h the closed form
  of :func:`~elastocav.reduced.dynamics.compute_held_material`, compiled as :func:`_held`) is
  solved by the same Newton iterations as
  :func:`~elastocav.reduced.dynamics._solve_with_uptake`, inside the kernel, started at the
  old level for a step's first secant iterate and at the last iterate's field for the others;
* the secant on the droplet radius starts at the radius extrapolated from the last steps (the
  time loop's error predictor) with the last step's secant slope, instead of at the old radius:
  it stops at the same tolerance, so R changes only in the last bits, with a quarter fewer field
  solves;
* the root of :math:`\max_t N(t; n) = 1` is sought in :math:`x = \log n` on
  :math:`f = \log N_\max`, which is nearly linear: :math:`N \propto 1/n` at fixed depletion and
  a denser cell is depleted more, so :math:`df/dx \le -1`. From the first run (the largest
  allowed density, as the standard search) secant steps with the last two runs' slope (clipped
  to [-20, -1]; -1.75 before there are two) and, with three runs, inverse quadratic interpolation
  where it agrees with the secant, kept inside the bracket once there is one, until
  :math:`|f| \le 10^{-4} s` (so the root lies within the standard search's tolerance, 1e-4 in
  :math:`\log n`, of the last run; s is the bracket's chord slope in [1, 2], 1 before there is a
  bracket) or the bracket is that narrow. Where :math:`f` is not smooth at that level (the
  adaptive steps of nearby densities differ; 1e-4 to 1e-3 at a few ensemble points), brentq takes
  over the bracket after four runs in it, as the standard search does. Every run is
  remembered; the answer's final radius and growth curve are those of the root's own run. A
  density takes 3-10 runs (median 5; 1-2 for Neo-Hookean) instead of 10-13.

So at equal resolution the fast path differs from the standard one only by round-off (the same
arithmetic in another order, a different tridiagonal solver, the secant's start) and by where two
root searches of the same tolerance stop; ``bench/bench_reduced.py --fast`` measures both over
the reference ensemble and the Fig. 2/3 sets (``bench/bench_reduced.md``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from elastocav.errors import RunIncomplete, RunInterrupted
from elastocav.geometry import FOUR_PI_OVER_3, cell_radius
from elastocav.materials import Breakage, Material, NeoHookean, UniformThresholds
from elastocav.parameters import Parameters
from elastocav.presets import get_preset
from elastocav.progress import progress_bar
from elastocav.protocols import CoolingProtocol

from .density import _LOG_N_XTOL, DEFAULT_N_CELLS, DEFAULT_RTOL, _check
from .dynamics import _NEWTON_MAX
from .loop import _MAX_GROWTH
from .simulate import check_uptake, max_density, simulate_cell

__all__ = ["FastCellRun", "FastDensity", "compile_kernels", "density_fast", "run_cell_fast"]

#: The kernels below, compiled by :func:`compile_kernels` on the first fast run.
_KERNELS = (
    "_swept",
    "_grid",
    "_held",
    "_contents",
    "_newton_uptake",
    "field_step",
    "_crossings",
    "_relative_deviation",
    "_pressure",
    "_step_kernel",
    "_c_sat_at",
    "_run_kernel",
)
_COMPILED: list[bool] = []


def compile_kernels() -> bool:
    """Compile the kernels with numba (optional, extra ``fast``; cached on disk) and return
    whether they are compiled. Without numba the same loops run in Python (the same numbers,
    about 100x slower). Lazy, so that importing :mod:`elastocav.reduced` does not import numba
    (about 0.5 s)."""
    if not _COMPILED:
        try:
            import numba
        except ImportError:  # pragma: no cover - depends on the installation
            _COMPILED.append(False)
            return False
        jit = numba.njit(cache=True, nogil=True)
        module = globals()
        for name in _KERNELS:  # callees first: a kernel's globals are bound when it compiles
            module[name] = jit(module[name])
        _warm_up()
        _COMPILED.append(True)
    return _COMPILED[0]


def _warm_up() -> None:
    """Call every kernel once with the argument types of a run, so that numba compiles them (or
    loads them from its cache: 0.5-1.5 s) here, before a progress bar says that the search runs.
    A Ctrl-C that lands in numba's cache callbacks is reported by Python as an ignored exception
    with a traceback on the terminal (the command still stops cleanly,
    :mod:`elastocav.app.interrupts`); after the warm-up no compiled call goes through them."""
    c = np.ones(4)
    faces, volumes = _new_grid(1.0, 2.0, 4)
    out = (np.empty(4), np.empty(5), np.empty(4))
    params = get_preset("fig3_breakage")  # an uptake of its Breakage ramp, then a run
    hp = _held_constants(params, 0.5 * params.c0)
    for uptake in (False, True):
        for held in (True, False):
            for bdf2 in (True, False):
                field_step(
                    c, faces, volumes, c, faces, volumes, bdf2, 1.1, 2.0, 1.0, 1.0, 1.0, 1.0, -1.0,
                    0.0, held, 4.0, 1.0, 0.0, *out, uptake, hp, c,
                )  # fmt: skip
    _contents(c, hp, out[0])
    # a run of the first second of the quench
    constants = _run_constants(params, CoolingProtocol.from_parameters(params), True)
    _run_kernel(8, 20.0, 1.0, 1e-2, *constants, _MAX_GROWTH)
    _crossings(c, volumes, 1.0, 1.0, 1.0, 0.0, 1.0)
    _relative_deviation(c, c, c, c, 1.0, 0.0, 0.0, 2)


def _grid(r_in, L, faces, volumes):
    r"""Fill ``faces`` (the geometric grid of :func:`~elastocav.reduced.grid.compute_faces`) and
    ``volumes`` (:func:`~elastocav.geometry.shell_volume`) of the cell of radius ``L`` around a
    droplet of radius ``r_in``.

    The faces are :math:`\exp((1-s)\log r_\mathrm{in} + s\log L)`, one exp per face instead of
    the two powers of compute_faces (the powers took a third of the field step's time): the same
    numbers up to a few units in the last place, the end points exact."""
    n_cells = volumes.size
    log_in, log_L = math.log(r_in), math.log(L)
    for f in range(1, n_cells):
        s = f / n_cells
        faces[f] = math.exp((1.0 - s) * log_in + s * log_L)
    faces[0], faces[n_cells] = r_in, L
    for i in range(n_cells):
        a, b = faces[i], faces[i + 1]
        volumes[i] = FOUR_PI_OVER_3 * (b - a) * (a * a + a * b + b * b)


def _new_grid(r_in: float, L: float, n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    faces, volumes = np.empty(n_cells + 1), np.empty(n_cells)
    _grid(r_in, L, faces, volumes)
    return faces, volumes


def _swept(a, b):
    return FOUR_PI_OVER_3 * (b - a) * (a * a + a * b + b * b)


def _held(c, hp):
    """(h, dh/dc) of :func:`~elastocav.reduced.dynamics.compute_held_material` at one
    concentration ``c``: the material per volume that the sub-cavitation droplets hold (the
    Breakage ramp's closed form), ``hp`` = :func:`_held_constants` (c_sat, ell, R_cav - ell,
    c_in kT, P_1, P_2, width, m c_in 4 pi/3, log P_1, log P_2).

    The logs of the ramp's ends come with ``hp``: where the driving P* lies outside the ramp,
    the clipped pressure is an end (the same numbers; this is the Newton iterations' innermost
    function)."""
    c_sat, ell, a, kT, P1, P2, width, scale = hp[0], hp[1], hp[2], hp[3], hp[4], hp[5], hp[6], hp[7]
    log_P1, log_P2 = hp[8], hp[9]
    tiny = np.finfo(np.float64).tiny
    P_star = max(kT * math.log(max(c, tiny) / c_sat), 0.0)
    b = a * P_star
    if P_star <= P1:  # lo = min(max(P*, P_1), P_2), and its log
        lo, log_lo = P1, log_P1
    elif P_star >= P2:
        lo, log_lo = P2, log_P2
    else:
        lo, log_lo = P_star, math.log(P_star)
    G2 = ell**3 * P2 + 3.0 * ell**2 * b * log_P2 - 3.0 * ell * b**2 / P2 - b**3 / (2.0 * P2**2)
    Gl = ell**3 * lo + 3.0 * ell**2 * b * log_lo - 3.0 * ell * b**2 / lo - b**3 / (2.0 * lo**2)
    mean_R3 = ((ell + a) ** 3 * (lo - P1) + G2 - Gl) / width
    h = scale * (mean_R3 - ell**3)
    if P_star <= 0.0:
        return h, 0.0
    dG2 = 3.0 * ell**2 * log_P2 - 6.0 * ell * b / P2 - 3.0 * b**2 / (2.0 * P2**2)
    dGl = 3.0 * ell**2 * log_lo - 6.0 * ell * b / lo - 3.0 * b**2 / (2.0 * lo**2)
    return h, scale * a * (dG2 - dGl) / width * kT / max(c, tiny)


def _held_constants(params: Parameters, c_sat: float) -> np.ndarray:
    """``hp`` of :func:`_held` for the parameters' law at saturation ``c_sat`` (the logs NaN
    where a ramp end is not positive: only the Breakage law, whose ends are, has an uptake)."""
    held = params.material.thresholds()
    return np.array(
        [
            c_sat,
            params.ell,
            params.R_cav - params.ell,
            params.c_in_kT,
            held.low,
            held.high,
            held.width,
            params.m * params.c_in * FOUR_PI_OVER_3,
            math.log(held.low) if held.low > 0.0 else math.nan,
            math.log(held.high) if held.high > 0.0 else math.nan,
        ]
    )


def _contents(c, hp, out):
    """``out`` = c + h(c): the material per volume of each cell with the uptake (``hp`` as in
    :func:`_held`, at the level's own c_sat)."""
    for i in range(c.size):
        out[i] = c[i] + _held(c[i], hp)[0]


#: Rows of :func:`field_step`'s work array (its vectors, and those of :func:`_newton_uptake`).
_WORK_ROWS = 13


def field_step(
    c_n, faces_n, vol_n, c_m, faces_m, vol_m, bdf2, R_new, L, c_b, dt, D, a0, a1, a2, held,
    removed_to, M_n, M_m, c, faces_new, vol_new, uptake, hp, c_guess, work=None,
):  # fmt: skip
    """One implicit step of radial diffusion on the moving grid: the arithmetic of
    :func:`~elastocav.reduced.dynamics.solve_field_step`, compiled.

    ``uptake``: the sub-cavitation droplets take up material (``hp`` as in :func:`_held`, at the
    new level's c_sat); ``c_n`` and ``c_m`` are then the old levels' contents c + h, and the
    nonlinear system is solved by Newton iterations from ``c_guess`` as
    :func:`~elastocav.reduced.dynamics._solve_with_uptake` does (without uptake ``hp`` and
    ``c_guess`` are unused).

    ``(c_n, faces_n, vol_n)``: concentrations, faces and shell volumes of the last level;
    ``(c_m, faces_m, vol_m)`` those of the level before (used when ``bdf2``); the new grid is the
    geometric one from ``R_new`` to ``L``. ``held``: the droplet is held in equilibrium with the
    first cell, which gives it what brings its content to ``removed_to`` (``c_b`` unused); else
    ``c_b`` is the Dirichlet value at the droplet. Writes the new concentrations, faces and
    volumes into ``c``, ``faces_new``, ``vol_new`` (numba returns scalars much faster than
    arrays). ``work``: a (:data:`_WORK_ROWS`, n + 1) array for the step's vectors (default: a
    new one; a run passes one to every step instead of allocating its 15 vectors per call).

    Returns the ``loss`` of solve_field_step, or NaN when a pivot of the tridiagonal factorisation
    (Thomas: the matrix is an M-matrix) vanishes or is not finite (the step is then refused).
    """
    n = c_n.size
    if work is None:
        work = np.empty((_WORK_ROWS, n + 1))
    _grid(R_new, L, faces_new, vol_new)
    rhs = work[0, :n]
    delta = work[1]
    for i in range(n):
        rhs[i] = -a1 * vol_n[i] * c_n[i]
    for f in range(n + 1):
        delta[f] = a0 * _swept(faces_n[f], faces_new[f])
    if bdf2:
        for i in range(n):
            rhs[i] -= a2 * vol_m[i] * c_m[i]
        for f in range(n + 1):
            delta[f] -= a2 * _swept(faces_m[f], faces_n[f])
    G = work[2]
    x0 = 0.5 * (faces_new[0] + faces_new[1])
    G[0] = 4.0 * np.pi * faces_new[0] ** 2 * D / (x0 - faces_new[0])
    for f in range(1, n):
        left = 0.5 * (faces_new[f - 1] + faces_new[f])
        right = 0.5 * (faces_new[f] + faces_new[f + 1])
        G[f] = 4.0 * np.pi * faces_new[f] ** 2 * D / (right - left)
    G[n] = 0.0
    delta[n] = 0.0
    loss = 0.0
    if held:
        G[0] = 0.0
        delta[0] = 0.0
        loss = a0 * removed_to + a1 * M_n + a2 * M_m
        rhs[0] -= loss
        c_b = 0.0
    Gdt, sp, sm = work[3], work[4], work[5]
    for f in range(n + 1):
        Gdt[f] = G[f] * dt
        sp[f] = max(delta[f], 0.0)
        sm[f] = min(delta[f], 0.0)
    # Thomas factorisation of the tridiagonal matrix (lower, diag, upper)
    vol_lhs, upper, factor, pivot = work[6, :n], work[7, :n], work[8, :n], work[9, :n]
    for i in range(n):
        vol_lhs[i] = a0 * vol_new[i]
    if uptake:
        return _newton_uptake(
            rhs, vol_lhs, Gdt, sp, sm, c_b, held, loss, hp, c_guess, c, upper, factor, pivot,
            work[10, :n], work[11, :n], work[12, :n],
        )  # fmt: skip
    for i in range(n - 1):
        upper[i] = -Gdt[i + 1] - sp[i + 1]
    for i in range(n):
        diag = vol_lhs[i] + Gdt[i] + Gdt[i + 1] - sm[i + 1] + sp[i]
        if i > 0:
            factor[i] = (-Gdt[i] + sm[i]) / pivot[i - 1]  # lower[i - 1] / pivot[i - 1]
            diag -= factor[i] * upper[i - 1]
        pivot[i] = diag
        if not (diag != 0.0 and math.isfinite(diag)):
            return math.nan
    b = work[10, :n]
    b[:] = rhs
    if not held:
        b[0] += (Gdt[0] - sm[0]) * c_b
    # solve, then one step of iterative refinement against the operator in flux form
    x = work[11, :n]
    for sweep in range(2):
        for i in range(1, n):
            b[i] -= factor[i] * b[i - 1]
        x[n - 1] = b[n - 1] / pivot[n - 1]
        for i in range(n - 2, -1, -1):
            x[i] = (b[i] - upper[i] * x[i + 1]) / pivot[i]
        if sweep == 0:
            for i in range(n):
                c[i] = x[i]
            flux_left = 0.0
            for i in range(n):
                left = c_b if i == 0 else c[i - 1]
                flux_i = Gdt[i] * (c[i] - left) + sp[i] * c[i] + sm[i] * left
                if i > 0:
                    b[i - 1] = rhs[i - 1] - (vol_lhs[i - 1] * c[i - 1] + flux_left - flux_i)
                flux_left = flux_i
            b[n - 1] = rhs[n - 1] - (vol_lhs[n - 1] * c[n - 1] + flux_left)
        else:
            for i in range(n):
                c[i] += x[i]
    if not held:
        loss = Gdt[0] * (c[0] - c_b) + sp[0] * c[0] + sm[0] * c_b
    return loss


def _newton_uptake(
    rhs0, vol_lhs, Gdt, sp, sm, c_b, held, loss, hp, c_guess, c, upper, lower, pivot, w, g, res
):
    """Newton iterations of :func:`field_step` with the uptake (the arithmetic of
    :func:`~elastocav.reduced.dynamics._solve_with_uptake`): contents V (c + h(c)), transfers
    carrying c + h, the tridiagonal Jacobian solved by Thomas. Writes c; returns the loss, NaN
    when the iterations do not converge or a pivot vanishes."""
    n = c.size
    w_b = 0.0 if held else c_b + _held(c_b, hp)[0]
    for i in range(n):
        c[i] = c_guess[i]
    for _ in range(_NEWTON_MAX):
        for i in range(n):
            h, dh = _held(c[i], hp)
            w[i] = c[i] + h
            g[i] = 1.0 + dh
        flux_left = 0.0
        for i in range(n):
            left_c = c_b if i == 0 else c[i - 1]
            left_w = w_b if i == 0 else w[i - 1]
            flux_i = Gdt[i] * (c[i] - left_c) + sp[i] * w[i] + sm[i] * left_w
            if i > 0:
                res[i - 1] = rhs0[i - 1] - (vol_lhs[i - 1] * w[i - 1] + flux_left - flux_i)
            flux_left = flux_i
        res[n - 1] = rhs0[n - 1] - (vol_lhs[n - 1] * w[n - 1] + flux_left)
        for i in range(n - 1):
            upper[i] = -Gdt[i + 1] - sp[i + 1] * g[i + 1]
        for i in range(n):
            diag = vol_lhs[i] * g[i] + Gdt[i] + Gdt[i + 1] + (sp[i] - sm[i + 1]) * g[i]
            if i > 0:
                lower[i] = (-Gdt[i] + sm[i] * g[i - 1]) / pivot[i - 1]
                diag -= lower[i] * upper[i - 1]
                res[i] -= lower[i] * res[i - 1]
            pivot[i] = diag
            if not (diag != 0.0 and math.isfinite(diag)):
                return math.nan
        res[n - 1] /= pivot[n - 1]
        for i in range(n - 2, -1, -1):
            res[i] = (res[i] - upper[i] * res[i + 1]) / pivot[i]
        step = 0.0
        size = 0.0
        for i in range(n):
            c[i] += res[i]
            step = max(step, abs(res[i]))
            size = max(size, abs(c[i]))
        if not math.isfinite(step):
            return math.nan
        if step <= 1e-15 * size:
            break
    else:
        return math.nan
    if held:
        return loss
    w0 = c[0] + _held(c[0], hp)[0]
    return Gdt[0] * (c[0] - c_b) + sp[0] * w0 + sm[0] * w_b


def _relative_deviation(c_new, c0, c1, c2, w0, w1, w2, count):
    """max_i |c_new - sum_k w_k c_k| / |c_new| over the ``count`` (2 or 3) extrapolated levels."""
    worst = 0.0
    for i in range(c_new.size):
        pred = w0 * c0[i] + w1 * c1[i]
        if count == 3:
            pred += w2 * c2[i]
        worst = max(worst, abs(c_new[i] - pred) / abs(c_new[i]))
    return worst


def _crossings(c, volumes, c_sat, c_in_kT, m, low, width):
    """m sum_i F(P*(c_i)) V_i for thresholds uniform in [low, low + width] (a step at ``low`` for
    width 0): :func:`~elastocav.reduced.dynamics.compute_crossings` with the uniform CDF of
    :meth:`~elastocav.materials.UniformThresholds.cdf`."""
    tiny = np.finfo(np.float64).tiny
    total = 0.0
    for i in range(c.size):
        P = c_in_kT * np.log(max(c[i], tiny) / c_sat)
        if width == 0.0:
            F = 1.0 if P >= low else 0.0
        else:
            F = min(max((P - low) / width, 0.0), 1.0)
        total += m * F * volumes[i]
    return total


#: The laws whose pressures :func:`_pressure` evaluates (:func:`_run_constants`).
_LAW_BREAKAGE, _LAW_NEO_HOOKEAN = 0, 1


def _pressure(law, R, cavitated, k0, k1, k2, k3):
    """The law's pressure on the cell's droplet: ``intact_pressure`` before cavitation,
    ``broken_pressure`` after, at the lowest threshold (the arithmetic of
    :func:`~elastocav.materials.breakage_ramp` and
    :func:`~elastocav.materials.neo_hookean_pressure`). Breakage: (k0, k1, k2, k3) = (ell, R_cav,
    P_cav, P_inf); Neo-Hookean: (E, ell_i, -, -)."""
    if law == _LAW_BREAKAGE:
        if cavitated:
            return k3
        return k2 * (max(R, k0) - k0) / (k1 - k0)
    x = k1 / max(R, np.finfo(np.float64).tiny)
    if x > 1.0:
        return 0.0
    return k0 * (5.0 / 6.0 - 2.0 * x / 3.0 - x**4 / 6.0)


def _step_kernel(
    c, faces_n, vol_n, M_n, c_m, faces_m, vol_m, M_m, bdf2, a0, a1, a2, dt, L, D, uptake,
    hp_n, hp_m, hp, cavitated, R_cav, R_guess, slope, law, k0, k1, k2, k3, c_sat, kT, vol, tol_c,
    first_slope, w_n, w_m, c_new, faces_new, vol_new, work,
):  # fmt: skip
    """One step of the cell's droplet and field: :class:`~elastocav.reduced.stepper.CellStepper`'s
    step (moving inner boundary, held droplet) with the law's pressure :func:`_pressure`.

    The droplet's radius solves the step's residual by secant iterations on :func:`field_step`
    (held: Eq. [Phi_eq]'s c_eq(R) minus the first cell's c; cavitated: the droplet's volume
    minus its content) to the stepper's tolerances. They start at ``R_guess`` (the extrapolation
    of the last radii to the new time) instead of the old radius, with the last step's secant
    slope: the iterations stop at the same tolerance, so this changes R only in the last bits,
    and it saves about a third of the field solves.

    ``c``, ``c_m``: the last two levels' concentrations (``c_m`` used when ``bdf2``); with
    ``uptake`` their contents c + h are formed into ``w_n``, ``w_m`` at the levels' own held
    constants ``hp_n``, ``hp_m`` (else ``w_n``, ``w_m`` are ``c``, ``c_m``). ``slope``: the last
    step's secant slope (NaN: none; then ``first_slope``, the stepper's first guess where the
    droplet is held). ``tol_c``: the held droplet's tolerance on c_eq - c_0. Writes the new
    level into ``c_new``, ``faces_new``, ``vol_new``; ``work``: :func:`field_step`'s work array.

    Returns (status, R, M, slope): status 0 accepted; 1 refused, the iterations did not
    converge (the slope memory is then reset: NaN); 2 the held droplet passes ``R_cav`` (it
    cavitates); 3 refused, a pivot vanished (the memory is kept: the standard stepper's
    FloatingPointError leaves it); M the droplet's content; the slope for the next step (NaN:
    none).
    """
    n = c.size
    if uptake:
        for i in range(n):
            w_n[i] = c[i] + _held(c[i], hp_n)[0]
        if bdf2:
            for i in range(n):
                w_m[i] = c_m[i] + _held(c_m[i], hp_m)[0]
    if not cavitated:
        tol = tol_c
        if slope != slope:
            slope = first_slope
    else:
        tol = M_n
        for i in range(n):
            tol += w_n[i] * vol_n[i]
        tol *= 1e-14
        if slope != slope or slope == 0.0:
            slope = vol * 3.0 * R_guess**2
    # the secant iterations (CellStepper._secant), the first at R_guess
    R0 = R1 = R_guess
    g0 = 0.0
    loss = 0.0
    new_slope = math.nan
    for it in range(59):  # the first residual and 58 iterations, as CellStepper._secant
        R = R0 if it == 0 else R1
        # Newton's start with the uptake: the old level, then the last iterate's field (R moves
        # little between iterates: 2.6 Newton iterations per field step instead of 3.5, at the
        # Fig. 3 set; the same root to round-off, 4e-12 in n)
        guess = c if it == 0 else c_new
        if cavitated:
            c_b = c_sat * math.exp(_pressure(law, R, True, k0, k1, k2, k3) / kT)
            loss = field_step(
                w_n, faces_n, vol_n, w_m, faces_m, vol_m, bdf2, R, L, c_b, dt, D, a0, a1, a2,
                False, 0.0, 0.0, 0.0, c_new, faces_new, vol_new, uptake, hp, guess, work,
            )  # fmt: skip
            if loss != loss:  # a vanishing pivot
                return 3, R, 0.0, math.nan
            g = vol * R**3 - (loss - a1 * M_n - a2 * M_m) / a0
        else:
            loss = field_step(
                w_n, faces_n, vol_n, w_m, faces_m, vol_m, bdf2, R, L, 0.0, dt, D, a0, a1, a2,
                True, vol * R**3, M_n, M_m, c_new, faces_new, vol_new, uptake, hp, guess, work,
            )  # fmt: skip
            if loss != loss:  # a vanishing pivot
                return 3, R, 0.0, math.nan
            g = c_sat * math.exp(_pressure(law, R, False, k0, k1, k2, k3) / kT) - c_new[0]
        if it == 0:
            g0 = g
            if abs(g0) <= tol:
                break
            R1 = max(R0 - g0 / slope, 0.5 * R0)
            continue
        if abs(g) <= tol or abs(R1 - R0) <= 1e-15 * R1:
            break
        if g == g0:
            return 1, R, 0.0, math.nan
        new_slope = (g - g0) / (R1 - R0)
        R2 = R1 - g / new_slope
        if not (math.isfinite(R2) and R2 > 0.0):
            return 1, R, 0.0, math.nan
        R0, g0 = R1, g
        R1 = R2
    else:
        return 1, R, 0.0, math.nan
    if not cavitated and R > R_cav:
        return 2, R, 0.0, new_slope
    return 0, R, (loss - a1 * M_n - a2 * M_m) / a0, new_slope


@dataclass(frozen=True)
class FastCellRun:
    """What :func:`run_cell_fast` keeps of one cell run (a :class:`~elastocav.reduced.CellResult`
    without the material bookkeeping and snapshots).

    Attributes:
        n: density (1/um^3); L: cell radius (um).
        times: accepted times (s) ``(T,)``.
        R: droplet radius (um) at those times ``(T,)``.
        N: expected number of threshold crossings in the cell at those times ``(T,)`` (the
            trace of :class:`~elastocav.reduced.observers.TraceObserver`; its running maximum is
            ``CellResult.N_max``, which :func:`~elastocav.reduced.solve_generations` reads).
        N_max: largest expected number of threshold crossings over the run (``max(N)``).
        t_cav: cavitation time of the central droplet (s), NaN if it never did.
        steps, rejected: accepted and rejected steps; stop_reason: ``"t_end reached"`` or why not.
    """

    n: float
    L: float
    times: np.ndarray
    R: np.ndarray
    N: np.ndarray
    N_max: float
    t_cav: float
    steps: int
    rejected: int
    stop_reason: str


def compiled_law(material: Material) -> bool:
    """Whether the compiled kernels know this law: the Breakage and Neo-Hookean laws themselves
    (not subclasses, which may change the pressure) with the base class's uniform thresholds.
    :func:`_run` runs any other law by :func:`~elastocav.reduced.simulate_cell`."""
    return (
        type(material) in (Breakage, NeoHookean)
        and type(material).threshold_cdf is Material.threshold_cdf
        and isinstance(material.growth_thresholds(), UniformThresholds)
    )


def _run_constants(params: Parameters, protocol: CoolingProtocol, uptake: bool) -> tuple:
    """The arguments of :func:`_run_kernel` after (n_cells, L, t_end, rtol) that depend only on
    the parameters: the law's code and constants (:func:`_pressure`), the thresholds of the
    crossing count, the held material's constants (:func:`_held`, c_sat in slot 0 set per
    level) and the protocol's breakpoints. Raises ValueError for a law the kernels do not know
    (the standard path, :func:`~elastocav.reduced.solve_density_dynamic`, runs any law)."""
    p, material = params, params.material
    P_cav = float(material.default_threshold())
    if not compiled_law(material):
        raise ValueError(
            f"the fast path of the cell model runs the Breakage and Neo-Hookean laws (with uniform "
            f"thresholds), not {material.title}: use elastocav.reduced.solve_density_dynamic"
        )
    if type(material) is Breakage:
        law = (_LAW_BREAKAGE, p.ell, p.R_cav, P_cav, p.P_inf)
    else:
        law = (_LAW_NEO_HOOKEAN, p.E, P_cav, 0.0, 0.0)
    thresholds = material.growth_thresholds()
    hp = _held_constants(params, 0.0)  # c_sat (slot 0) is set per level
    bp_t, bp_v = (np.asarray(a, dtype=float) for a in protocol.breakpoints)
    return (
        *law,
        float(material.growth_pressure(P_cav)),
        thresholds.low,
        thresholds.width,
        bool(uptake),
        hp,
        bp_t,
        bp_v,
        p.ell,
        p.c0,
        p.c_in,
        p.c_in_kT,
        p.D,
        p.R_cav,
        p.m,
    )


def _c_sat_at(t, bp_t, bp_v):
    """c_sat(t) of the protocol: piecewise linear between its breakpoints, constant outside
    (:meth:`~elastocav.protocols.CoolingProtocol.c_sat`'s interpolation)."""
    if t <= bp_t[0]:
        return bp_v[0]
    if t >= bp_t[-1]:
        return bp_v[-1]
    k = np.searchsorted(bp_t, t, side="right") - 1
    t0, t1 = bp_t[k], bp_t[k + 1]
    return bp_v[k] + (t - t0) * (bp_v[k + 1] - bp_v[k]) / (t1 - t0)


def _run_kernel(
    n_cells, L, t_end, rtol, law, k0, k1, k2, k3, P_top, low, width, uptake, hp_base, bp_t,
    bp_v, ell, c0, c_in, kT, D, R_cav, m, max_growth,
):  # fmt: skip
    """The time loop of :func:`~elastocav.reduced.loop.run_time_loop` for the cell (moving inner
    boundary, held droplet until it cavitates), with the trace observer's crossing count, compiled
    (the arithmetic of :class:`~elastocav.reduced.stepper.CellStepper` and the loop's step
    control; the steps by :func:`_step_kernel`).

    The last three accepted levels are rows of small arrays (oldest first), the variable-step BDF2
    coefficients those of :func:`~elastocav.reduced.dynamics.compute_bdf_coefficients`, the error
    estimate that of :func:`~elastocav.reduced.loop._error_estimate` (the extrapolation of the
    last two or three levels to the new time by Lagrange weights).

    Returns (times, R, N, t_cav, steps, rejected, stop): stop 0 for "t_end reached", 1 for a step
    size underflow.
    """
    n = n_cells
    dt_max = t_end / 50.0
    dt_event = 1e-5 * t_end
    dt_after = 1e-3 * R_cav**2 / D
    dt = 1e-3 * min(t_end, L * L / D)
    vol = FOUR_PI_OVER_3 * c_in
    # the history: rows 0..count-1, oldest first
    H_t, H_R, H_M = np.empty(3), np.empty(3), np.empty(3)
    H_c, H_f, H_v = np.empty((3, n)), np.empty((3, n + 1)), np.empty((3, n))
    H_t[0], H_R[0], H_M[0] = 0.0, ell, c_in * FOUR_PI_OVER_3 * ell**3
    H_c[0, :] = c0
    _grid(ell, L, H_f[0], H_v[0])
    count = 1
    hp_n, hp_m, hp = hp_base.copy(), hp_base.copy(), hp_base.copy()
    w_n, w_m = np.empty(n), np.empty(n)
    c_new, f_new, v_new = np.empty(n), np.empty(n + 1), np.empty(n)
    work = np.empty((_WORK_ROWS, n + 1))  # field_step's work arrays, allocated once a run
    w = np.zeros(3)
    slopes = np.array([math.nan, math.nan])  # last secant slopes: held, cavitated droplet
    cavitated, t_cav = False, math.nan
    targets = np.unique(np.concatenate((bp_t, np.array([t_end]))))
    targets = targets[(targets > 0.0) & (targets <= t_end)]
    N0 = _crossings(H_c[0], H_v[0], _c_sat_at(0.0, bp_t, bp_v), kT, m, low, width)
    times, radii, crossings = [0.0], [ell], [N0]
    steps = rejected = k = 0
    stop = 0
    while H_t[count - 1] < t_end:
        last = count - 1
        t = H_t[last]
        while k < targets.size and targets[k] <= t * (1 + 1e-14):
            k += 1
        t_next = targets[k] if k < targets.size else t_end
        dt = min(dt, dt_max)
        landing = t + dt >= t_next * (1 - 1e-12)
        step_dt = t_next - t if landing else dt
        t_new = t + step_dt
        # the extrapolation of the last levels to the new time: the error estimate's
        # prediction, and the secant's start
        R_guess = R_pred = H_R[last]
        first = max(count - 3, 0)
        if count >= 2:
            for j in range(first, count):
                wj = 1.0
                for i in range(first, count):
                    if i != j:
                        wj *= (t_new - H_t[i]) / (H_t[j] - H_t[i])
                w[j - first] = wj
            R_pred = 0.0
            for j in range(first, count):
                R_pred += w[j - first] * H_R[j]
            R_guess = R_pred
            if not R_guess > 0.0:
                R_guess = H_R[last]
        c_sat = _c_sat_at(t_new, bp_t, bp_v)
        if count >= 2:  # variable-step BDF2 with the level before
            prev = count - 2
            ratio = step_dt / (t - H_t[prev])
            a0, a1, a2 = (
                (1.0 + 2.0 * ratio) / (1.0 + ratio),
                -(1.0 + ratio),
                ratio * ratio / (1.0 + ratio),
            )
            bdf2, M_m, t_m = True, H_M[prev], H_t[prev]
        else:  # backward Euler
            prev = last
            a0, a1, a2 = 1.0, -1.0, 0.0
            bdf2, M_m, t_m = False, 0.0, t
        hp[0] = c_sat
        hp_n[0] = _c_sat_at(t, bp_t, bp_v)
        hp_m[0] = _c_sat_at(t_m, bp_t, bp_v)
        first_slope = math.nan
        if not cavitated:  # the stepper's first guess of d(c_eq - c_0)/dR (CellStepper._step)
            first_slope = c_sat * math.exp(P_top / kT) * P_top / ((R_cav - ell) * kT)
            first_slope += a0 * c_in * 4.0 * np.pi * H_R[last] ** 2 / H_v[last, 0]
        which = 1 if cavitated else 0
        contents_n, contents_m = (w_n, w_m) if uptake else (H_c[last], H_c[prev])
        status, R, M, slope = _step_kernel(
            H_c[last], H_f[last], H_v[last], H_M[last], H_c[prev], H_f[prev], H_v[prev], M_m,
            bdf2, a0, a1, a2, step_dt, L, D, uptake, hp_n, hp_m, hp, cavitated, R_cav, R_guess,
            slopes[which], law, k0, k1, k2, k3, c_sat, kT, vol, 1e-15 * c0, first_slope,
            contents_n, contents_m, c_new, f_new, v_new, work,
        )  # fmt: skip
        if status != 3:  # a vanishing pivot leaves the memory as it was (CellStepper)
            slopes[which] = slope
        if status == 2:  # the held droplet passes R_cav: cavitation, located to dt_event
            if step_dt > dt_event:
                rejected += 1
                dt = max(step_dt / 4.0, dt_event)
                continue
            cavitated, t_cav = True, t
            if last != 0:  # the history restarts at this level
                H_t[0], H_R[0], H_M[0] = H_t[last], H_R[last], H_M[last]
                H_c[0, :], H_f[0, :], H_v[0, :] = H_c[last], H_f[last], H_v[last]
            count = 1
            dt = dt_after
            continue
        if status != 0:
            rejected += 1
            dt = step_dt / 4.0
            if dt < 1e-12 * max(t_end, 1.0):
                stop = 1
                break
            continue
        factor = max_growth
        if count >= 2:
            levels = count - first
            c2 = H_c[first + 2] if levels == 3 else H_c[first]
            w2 = w[2] if levels == 3 else 0.0
            err_c = _relative_deviation(
                c_new, H_c[first], H_c[first + 1], c2, w[0], w[1], w2, levels
            )
            err_R = abs(R - R_pred) / R
            if levels >= 3:
                err, order = 0.25 * max(err_c, err_R), 3.0
            else:
                err, order = 0.5 * max(err_c, err_R), 2.0
            if err > rtol:
                rejected += 1
                dt = step_dt * max(0.2, 0.9 * (rtol / err) ** (1.0 / order))
                continue
            factor = min(max_growth, max(0.2, 0.9 * (rtol / max(err, 1e-300)) ** (1.0 / order)))
        if count == 3:  # drop the oldest level
            for j in range(2):
                H_t[j], H_R[j], H_M[j] = H_t[j + 1], H_R[j + 1], H_M[j + 1]
                H_c[j, :], H_f[j, :], H_v[j, :] = H_c[j + 1], H_f[j + 1], H_v[j + 1]
            count = 2
        H_t[count], H_R[count], H_M[count] = t_new, R, M
        H_c[count, :], H_f[count, :], H_v[count, :] = c_new, f_new, v_new
        count += 1
        steps += 1
        dt = max(dt, step_dt * factor) if landing else step_dt * factor
        times.append(t_new)
        radii.append(R)
        crossings.append(_crossings(c_new, v_new, c_sat, kT, m, low, width))
    return (np.array(times), np.array(radii), np.array(crossings), t_cav, steps, rejected, stop)


def run_cell_fast(
    params: Parameters,
    n: float,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    t_end: float | None = None,
    uptake: bool = False,
) -> FastCellRun:
    """One cell run of :func:`~elastocav.reduced.simulate_cell` (its defaults: moving inner
    boundary, held before cavitation, lowest threshold; ``uptake`` as there) at ``n_cells`` and
    ``rtol``, with the same step control (:mod:`~elastocav.reduced.loop`), returning a
    :class:`FastCellRun`.

    Raises ValueError for arguments outside the ranges of :func:`simulate_cell`.
    """
    params.material.require("reduced")
    n_hi = max_density(params)
    if not (isinstance(n, (int, float)) and math.isfinite(n) and 0.0 < n <= n_hi):
        raise ValueError(f"parameter n={n!r} outside the allowed range (0, {n_hi:.6g}] 1/um^3")
    if not (isinstance(n_cells, (int, np.integer)) and n_cells >= 4):
        raise ValueError(f"parameter n_cells={n_cells!r} outside the allowed range: integer >= 4")
    if not (math.isfinite(rtol) and 0.0 < rtol <= 0.1):
        raise ValueError(f"parameter rtol={rtol!r} outside the allowed range (0, 0.1]")
    protocol = CoolingProtocol.from_parameters(params)
    t_end = protocol.t_final if t_end is None else float(t_end)
    if not (math.isfinite(t_end) and t_end > 0.0):
        raise ValueError(f"parameter t_end={t_end!r} outside the allowed range (0, inf) s")
    check_uptake(params, uptake)
    compile_kernels()
    return _run(params, protocol, n, n_cells, t_end, rtol, uptake)


def _run(params, protocol, n, n_cells, t_end, rtol, uptake) -> FastCellRun:
    """One cell run at density ``n`` by :func:`_run_kernel` (arguments checked by the caller);
    for a law the kernels do not know (:func:`compiled_law`) by the standard path."""
    if not compiled_law(params.material):
        # the same run as the kernels' where they know the law (tests/reduced/test_fast.py), so
        # every caller (density_fast, run_cell_fast, solve_generations(fast=True), the runner's
        # "reduced" model, the density model "cell") works for any law that runs "reduced"
        try:
            res = simulate_cell(params, n, n_cells=n_cells, rtol=rtol, t_end=t_end, uptake=uptake)
        except RunIncomplete as err:  # as the kernels: the stop reason says it, the callers raise
            res = err.partial
        return FastCellRun(
            n=float(n),
            L=float(cell_radius(n)),
            times=res.times,
            R=res.R,
            N=res.N,
            N_max=float(res.N.max()),
            t_cav=float(res.t_cav),
            steps=int(res.steps),
            rejected=int(res.rejected),
            stop_reason=res.stop_reason,
        )
    L = float(cell_radius(n))
    times, R, N, t_cav, steps, rejected, stop = _run_kernel(
        int(n_cells), L, float(t_end), float(rtol), *_run_constants(params, protocol, uptake),
        _MAX_GROWTH,
    )  # fmt: skip
    return FastCellRun(
        n=float(n),
        L=L,
        times=times,
        R=R,
        N=N,
        N_max=float(N.max()),
        t_cav=float(t_cav),
        steps=int(steps),
        rejected=int(rejected),
        stop_reason="t_end reached" if stop == 0 else "step size underflow",
    )


@dataclass(frozen=True)
class FastDensity:
    """Result of :func:`density_fast`.

    Attributes:
        n: density of cavitated droplets (1/um^3), the root of max_t N = 1.
        R_final: droplet radius at ``t_end`` of the run at n (um); t_cav: its cavitation time (s).
        times: that run's accepted times (s).
        R: that run's radii (um) at those times.
        n_cells, rtol: resolution.
        evaluations: cell runs of the root search (its final run included).
        n_coarse, error_estimate: with ``error_estimate=True`` the root at half the cells and
            twice the tolerance and ``|n - n_coarse| / n``, as in
            :func:`~elastocav.reduced.density_dynamic_details` (else NaN).
        wall_time: s.
    """

    n: float
    R_final: float
    t_cav: float
    times: np.ndarray
    R: np.ndarray
    n_cells: int
    rtol: float
    evaluations: int
    n_coarse: float
    error_estimate: float
    wall_time: float


#: Root search (module docstring): the slope d log N / d log n assumed for the first step (the
#: chord from the largest density to the root has a median -1.71, range -1.53 to -2.13, over the
#: Breakage points of the reference ensemble; Neo-Hookean: -1), the steepest slope a secant may
#: use (a shallower one than -1 is replaced by -1), the largest step in log n (three decades; two
#: from a run without any crossing, whose log N = log 1e-300 says nothing of the distance) and
#: the most runs.
_FIRST_SLOPE = -1.75
_STEEPEST_SLOPE = -20.0
_MAX_STEP = math.log(1000.0)
_BLIND_STEP = math.log(100.0)
_MAX_RUNS = 40
#: Largest |log(n_coarse / n)| that the error estimate takes from one secant step.
_ONE_STEP = 0.05
#: log N of a run without any crossing (N = 0 is floored at 1e-300): no slope is taken from it.
_NO_CROSSINGS = math.log(1e-300) + 1.0


#: Runs inside a bracket before the search hands it to brentq (a smooth log N converges in 2-4).
_BRACKETED_RUNS = 4


def _slope(recent, x: float) -> float:
    """The secant slope d log N / d log n through the last two points with crossings, if the
    last is at x, clipped to [_STEEPEST_SLOPE, -1] (module docstring); else _FIRST_SLOPE."""
    if len(recent) >= 2 and recent[-1][0] == x:
        (x0, f0), (x1, f1) = recent[-2:]
        return min(max((f1 - f0) / (x1 - x0), _STEEPEST_SLOPE), -1.0)
    return _FIRST_SLOPE


def _inverse_quadratic(points) -> float:
    """The x where the parabola x(f) through three points (x, f) has f = 0 (NaN if two f agree)."""
    (x0, f0), (x1, f1), (x2, f2) = points
    if f0 == f1 or f1 == f2 or f0 == f2:
        return math.nan
    return (
        x0 * f1 * f2 / ((f0 - f1) * (f0 - f2))
        + x1 * f0 * f2 / ((f1 - f0) * (f1 - f2))
        + x2 * f0 * f1 / ((f2 - f0) * (f2 - f1))
    )


def _root(
    params: Parameters,
    n_cells: int,
    rtol: float,
    n_start: float | None,
    bar=None,
    uptake: bool = False,
    xtol: float = _LOG_N_XTOL,
):
    """Root in log n of log max_t N to ``xtol`` in log n (module docstring): (n, its run, runs
    used, the last slope d log N / d log n)."""
    compile_kernels()
    protocol = CoolingProtocol.from_parameters(params)
    t_final = protocol.t_final
    runs: dict[float, FastCellRun] = {}
    n_hi = min(params.m, max_density(params))
    hi = math.log(n_hi)

    def f(x: float) -> float:
        if x not in runs:
            n = math.exp(x)
            run = _run(params, protocol, n, n_cells, t_final, rtol, uptake)
            if run.stop_reason != "t_end reached":
                raise ValueError(
                    f"cell run at n = {n:.6g} 1/um^3 stopped: {run.stop_reason} (rtol={rtol!r})"
                )
            runs[x] = run
            if bar is not None:
                bar.update(1)
        return math.log(max(runs[x].N_max, 1e-300))

    x = hi if n_start is None else min(math.log(n_start), hi)
    fx = f(x)
    if x == hi and fx >= 0.0:
        raise ValueError(
            f"no density with one crossing per cell: even at n = {n_hi:.4g} 1/um^3 (the smallest "
            f"cell allowed, or n = m) there are {math.exp(fx):.4g} crossings; parameter "
            f"eta_over_m={params.eta_over_m:.4g} Pa um^3 must be larger (allowed range: where this "
            "count is < 1)"
        )
    floor = hi - 12.0 * math.log(10.0)
    below = above = None  # the nearest points with f > 0 (n below the root) and f < 0
    recent: list[tuple[float, float]] = []  # the last three points with crossings (N > 0)
    bracketed_runs = 0
    for _ in range(_MAX_RUNS):
        if fx >= 0.0 and (below is None or x > below[0]):
            below = (x, fx)
        if fx < 0.0 and (above is None or x < above[0]):
            above = (x, fx)
        if fx > _NO_CROSSINGS:
            recent = [*recent[-2:], (x, fx)]
        # |d log N / d log n| >= 1, so |log N| <= xtol puts the root within xtol in log n; once
        # bracketed, the chord across the bracket (which averages the noise of log N) says how
        # much steeper it is, up to 2
        steepness = 1.0
        if below is not None and above is not None:
            chord = (above[1] - below[1]) / (above[0] - below[0])
            steepness = min(max(-chord, 1.0), 2.0)
        if abs(fx) <= xtol * steepness:
            return math.exp(x), runs[x], len(runs), _slope(recent, x)
        if below is not None and above is not None:
            if above[0] - below[0] <= xtol:  # bracketed to the tolerance
                x = min((below, above), key=lambda point: abs(point[1]))[0]
                return math.exp(x), runs[x], len(runs), _slope(recent, x)
            bracketed_runs += 1
            if bracketed_runs > _BRACKETED_RUNS:
                # log N is not smooth at this level (the adaptive steps of nearby densities
                # differ: about 1e-3 at br42); brentq finds a sign change as the standard does
                x = brentq(f, below[0], above[0], xtol=xtol, rtol=1e-12)
                f(x)
                return math.exp(x), runs[x], len(runs), _slope(recent, x)
        slope = _slope(recent, x)
        limit = _MAX_STEP if fx > _NO_CROSSINGS else _BLIND_STEP
        step = max(min(-fx / slope, limit), -limit)
        if len(recent) == 3 and recent[-1][0] == x:
            # inverse quadratic interpolation through the last three points: log N is not quite
            # linear in log n, and this saves about one run; taken only where it agrees with the
            # secant's direction and goes at most twice as far
            guess = _inverse_quadratic(recent) - x
            if math.isfinite(guess) and guess * step > 0.0 and abs(guess) <= 2.0 * abs(step):
                step = guess
        x_new = min(x + step, hi)
        if below is not None and above is not None:
            if not below[0] < x_new < above[0]:  # false position inside the bracket
                x_new = below[0] - below[1] * (above[0] - below[0]) / (above[1] - below[1])
        elif x == hi and x_new >= hi:
            raise ValueError(
                f"no density with one crossing per cell: even at n = {n_hi:.4g} 1/um^3 there "
                f"are {math.exp(fx):.4g} crossings; parameter eta_over_m="
                f"{params.eta_over_m:.4g} Pa um^3 must be larger"
            )
        if x_new < floor:
            raise ValueError(
                f"no density with one crossing per cell above n = {math.exp(floor):.3g} "
                f"1/um^3; parameter eta_over_m={params.eta_over_m:.4g} Pa um^3 must be smaller"
            )
        x, fx = x_new, f(x_new)
    raise ValueError(f"the root search for n did not converge in {_MAX_RUNS} cell runs")


def density_fast(
    params: Parameters,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    rtol: float = DEFAULT_RTOL,
    t_end: float | None = None,
    error_estimate: bool = False,
    n_start: float | None = None,
    progress: bool = False,
    uptake: bool = False,
    xtol: float = _LOG_N_XTOL,
) -> FastDensity:
    """The cell model's density and final radius by the fast path (module docstring).

    The answer of :func:`~elastocav.reduced.solve_density_dynamic` (and of the final radius of
    :func:`~elastocav.reduced.simulate_cell` at it) at the same ``n_cells`` and ``rtol``, to the
    root search's tolerance; ``bench/bench_reduced.md`` gives the measured differences and times.

    Args:
        params: physical parameters (a law that the ``"reduced"`` model runs, any protocol).
        n_cells, rtol: resolution (``n_cells >= 8``, ``0 < rtol <= 0.05``).
        t_end: time of ``R_final`` and end of ``times``/``R`` (s), default the end of the quench
            (the density always uses the whole quench).
        error_estimate: also the root at half the cells and twice ``rtol``, as
            :func:`~elastocav.reduced.density_dynamic_details` does: one coarse run at n and one
            secant step with the fine search's last slope where that step is at most
            :data:`_ONE_STEP` in log n (the step's own error, about curvature x step^2, is then
            below 1e-3 of n, i.e. a few % of the estimate), else a coarse root search from n.
        n_start: density of the first run of the search (default: the largest allowed, as the
            standard search); a guess near the root saves runs, any positive value is safe.
        progress: show a tqdm bar counting the cell runs of the root search.
        uptake: the sub-cavitation droplets take up material (Breakage only), as
            ``solve_density_dynamic(..., uptake=True)``: each holds the radius where its ramp
            balances the local driving, so the dilute phase is buffered by their volume.
        xtol: tolerance of the root in log n (``0 < xtol <= 0.05``); default the standard
            search's, 1e-4 (the density model ``"cell"`` takes a looser one,
            :data:`~elastocav.reduced.calibrated.CELL_ROOT_XTOL`).

    Raises:
        NoCavitationError: when even the softest droplet never cavitates.
        ValueError: for arguments outside their ranges, when no density gives one crossing, or
            when a cell run does not finish.
    """
    start = time.perf_counter()
    _check(params, n_cells, rtol)
    if not (isinstance(xtol, (int, float)) and 0.0 < xtol <= 0.05):
        raise ValueError(f"parameter xtol={xtol!r} outside the allowed range (0, 0.05]")
    params.material.require("reduced")
    check_uptake(params, uptake)
    compile_kernels()  # before the bar: loading the kernels takes 0.5-1.5 s (see _warm_up)
    bar = None
    if progress:  # counts cell runs, as the standard search's bar (a search has no known length)
        bar = progress_bar(
            None,
            description=f"root search for n ({n_cells} cells, fast path)",
            unit="cell runs",
            enabled=True,
        )
    try:
        n, run, calls, slope = _root(params, int(n_cells), rtol, n_start, bar, uptake, xtol)
    except KeyboardInterrupt as err:  # Ctrl-C: no density (as the standard search says it)
        raise RunInterrupted(
            f"dynamic density search (fast path) interrupted; no density was found ({err})"
        ) from err
    finally:
        if bar is not None:
            bar.close()
    if t_end is not None and t_end != run.times[-1]:
        run = run_cell_fast(params, n, n_cells=n_cells, rtol=rtol, t_end=t_end, uptake=uptake)
        if run.stop_reason != "t_end reached":
            raise ValueError(
                f"cell run at n = {n:.6g} 1/um^3 to t_end = {t_end:g} s stopped: "
                f"{run.stop_reason} (rtol={rtol!r})"
            )
    n_coarse = estimate = math.nan
    if error_estimate:
        coarse = max(8, int(n_cells) // 2)
        coarse_rtol = min(2.0 * rtol, 0.05)
        log_N = math.log(
            max(
                run_cell_fast(params, n, n_cells=coarse, rtol=coarse_rtol, uptake=uptake).N_max,
                1e-300,
            )
        )
        if abs(log_N / slope) <= _ONE_STEP:  # one secant step with the fine search's slope
            n_coarse = n * math.exp(-log_N / slope)
        else:
            n_coarse = _root(params, coarse, coarse_rtol, n, None, uptake, xtol)[0]
        estimate = abs(n - n_coarse) / n
    return FastDensity(
        n=n,
        R_final=float(run.R[-1]),
        t_cav=run.t_cav,
        times=run.times,
        R=run.R,
        n_cells=int(n_cells),
        rtol=float(rtol),
        evaluations=calls,
        n_coarse=n_coarse,
        error_estimate=estimate,
        wall_time=time.perf_counter() - start,
    )
