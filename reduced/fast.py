r"""Fast path of the cell model's density and final radius (issue 11: <= 50 ms per density).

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
  :mod:`~elastocav.reduced.loop` and :mod:`~elastocav.reduced.stepper`, written without the
  observers and state objects (the law's pressures, Eq. [Phi_eq] and the crossing count,
  Eq. [Cummulative_distribution], are asked of the material as there);
* with the uptake, the field step's nonlinear system (the cells hold c + h(c), h the closed form
  of :func:`~elastocav.reduced.dynamics.compute_held_material`, compiled as :func:`_held`) is
  solved by the same Newton iterations as
  :func:`~elastocav.reduced.dynamics._solve_with_uptake`, inside the kernel;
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

import bisect
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from elastocav.errors import RunInterrupted
from elastocav.geometry import FOUR_PI_OVER_3, cell_radius
from elastocav.materials import Material, UniformThresholds
from elastocav.parameters import Parameters
from elastocav.progress import progress_bar
from elastocav.protocols import CoolingProtocol

from .density import _LOG_N_XTOL, DEFAULT_N_CELLS, DEFAULT_RTOL, _check
from .dynamics import _NEWTON_MAX, compute_bdf_coefficients, compute_crossings
from .loop import _MAX_GROWTH
from .simulate import check_uptake, max_density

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
    hp = np.array([0.5, 0.1, 0.9, 1.0, 0.1, 1.0, 0.9, 1e-3])  # an uptake of the Breakage ramp
    for uptake in (False, True):
        for held in (True, False):
            for bdf2 in (True, False):
                field_step(
                    c, faces, volumes, c, faces, volumes, bdf2, 1.1, 2.0, 1.0, 1.0, 1.0, 1.0, -1.0,
                    0.0, held, 4.0, 1.0, 0.0, *out, uptake, hp, c,
                )  # fmt: skip
    _contents(c, hp, out[0])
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
    Breakage ramp's closed form), ``hp`` = (c_sat, ell, R_cav - ell, c_in kT, P_1, P_2, width,
    m c_in 4 pi/3)."""
    c_sat, ell, a, kT, P1, P2, width, scale = hp[0], hp[1], hp[2], hp[3], hp[4], hp[5], hp[6], hp[7]
    tiny = np.finfo(np.float64).tiny
    P_star = max(kT * math.log(max(c, tiny) / c_sat), 0.0)
    b = a * P_star
    lo = min(max(P_star, P1), P2)
    G2 = (
        ell**3 * P2 + 3.0 * ell**2 * b * math.log(P2) - 3.0 * ell * b**2 / P2 - b**3 / (2.0 * P2**2)
    )
    Gl = (
        ell**3 * lo + 3.0 * ell**2 * b * math.log(lo) - 3.0 * ell * b**2 / lo - b**3 / (2.0 * lo**2)
    )
    mean_R3 = ((ell + a) ** 3 * (lo - P1) + G2 - Gl) / width
    h = scale * (mean_R3 - ell**3)
    if P_star <= 0.0:
        return h, 0.0
    dG2 = 3.0 * ell**2 * math.log(P2) - 6.0 * ell * b / P2 - 3.0 * b**2 / (2.0 * P2**2)
    dGl = 3.0 * ell**2 * math.log(lo) - 6.0 * ell * b / lo - 3.0 * b**2 / (2.0 * lo**2)
    return h, scale * a * (dG2 - dGl) / width * kT / max(c, tiny)


def _contents(c, hp, out):
    """``out`` = c + h(c): the material per volume of each cell with the uptake (``hp`` as in
    :func:`_held`, at the level's own c_sat)."""
    for i in range(c.size):
        out[i] = c[i] + _held(c[i], hp)[0]


def field_step(
    c_n, faces_n, vol_n, c_m, faces_m, vol_m, bdf2, R_new, L, c_b, dt, D, a0, a1, a2, held,
    removed_to, M_n, M_m, c, faces_new, vol_new, uptake, hp, c_guess,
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
    arrays).

    Returns the ``loss`` of solve_field_step, or NaN when a pivot of the tridiagonal factorisation
    (Thomas: the matrix is an M-matrix) vanishes or is not finite (the step is then refused).
    """
    n = c_n.size
    _grid(R_new, L, faces_new, vol_new)
    rhs = np.empty(n)
    delta = np.empty(n + 1)
    for i in range(n):
        rhs[i] = -a1 * vol_n[i] * c_n[i]
    for f in range(n + 1):
        delta[f] = a0 * _swept(faces_n[f], faces_new[f])
    if bdf2:
        for i in range(n):
            rhs[i] -= a2 * vol_m[i] * c_m[i]
        for f in range(n + 1):
            delta[f] -= a2 * _swept(faces_m[f], faces_n[f])
    G = np.empty(n + 1)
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
    Gdt = np.empty(n + 1)
    sp = np.empty(n + 1)
    sm = np.empty(n + 1)
    for f in range(n + 1):
        Gdt[f] = G[f] * dt
        sp[f] = max(delta[f], 0.0)
        sm[f] = min(delta[f], 0.0)
    # Thomas factorisation of the tridiagonal matrix (lower, diag, upper)
    vol_lhs = np.empty(n)
    upper = np.empty(n)
    factor = np.empty(n)
    pivot = np.empty(n)
    for i in range(n):
        vol_lhs[i] = a0 * vol_new[i]
    if uptake:
        return _newton_uptake(
            rhs, vol_lhs, Gdt, sp, sm, c_b, held, loss, hp, c_guess, c, upper, factor, pivot
        )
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
    b = rhs.copy()
    if not held:
        b[0] += (Gdt[0] - sm[0]) * c_b
    # solve, then one step of iterative refinement against the operator in flux form
    x = np.empty(n)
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
    rhs0, vol_lhs, Gdt, sp, sm, c_b, held, loss, hp, c_guess, c, upper, lower, pivot
):
    """Newton iterations of :func:`field_step` with the uptake (the arithmetic of
    :func:`~elastocav.reduced.dynamics._solve_with_uptake`): contents V (c + h(c)), transfers
    carrying c + h, the tridiagonal Jacobian solved by Thomas. Writes c; returns the loss, NaN
    when the iterations do not converge or a pivot vanishes."""
    n = c.size
    w = np.empty(n)
    g = np.empty(n)
    res = np.empty(n)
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


@dataclass(frozen=True)
class FastCellRun:
    """What :func:`run_cell_fast` keeps of one cell run (a :class:`~elastocav.reduced.CellResult`
    without the material bookkeeping and snapshots).

    Attributes:
        n: density (1/um^3); L: cell radius (um).
        times: accepted times (s) ``(T,)``.
        R: droplet radius (um) at those times ``(T,)``.
        N_max: largest expected number of threshold crossings over the run.
        t_cav: cavitation time of the central droplet (s), NaN if it never did.
        steps, rejected: accepted and rejected steps; stop_reason: ``"t_end reached"`` or why not.
    """

    n: float
    L: float
    times: np.ndarray
    R: np.ndarray
    N_max: float
    t_cav: float
    steps: int
    rejected: int
    stop_reason: str


class _Cell:
    """The stepper of :class:`~elastocav.reduced.stepper.CellStepper` (held, moving; with or
    without ``uptake``) on plain tuples ``(t, c, R, M)``."""

    def __init__(
        self,
        params: Parameters,
        protocol: CoolingProtocol,
        L: float,
        n_cells: int,
        uptake: bool = False,
    ):
        self.p = params
        self.uptake = bool(uptake)
        # the held material's constants (_held), c_sat in slot 0 set per level
        held = params.material.thresholds()
        self._hp = np.array(
            [
                0.0,
                params.ell,
                params.R_cav - params.ell,
                params.c_in_kT,
                held.low,
                held.high,
                held.width,
                params.m * params.c_in * FOUR_PI_OVER_3,
            ]
        )
        self.material = params.material
        self.protocol = protocol
        self.L = L
        self.n_cells = n_cells
        self.P_cav = self.material.default_threshold()
        self.P_top = float(self.material.growth_pressure(self.P_cav))
        self.vol = FOUR_PI_OVER_3 * params.c_in
        self.kT = params.c_in_kT
        self._intact = self.material.intact_pressure
        self._broken = self.material.broken_pressure
        times, values = protocol.breakpoints
        self._times, self._values = times.tolist(), values.tolist()
        # the crossing count compiled where the law's CDF is the uniform one of the base class
        thresholds = self.material.growth_thresholds()
        self.uniform = type(self.material).threshold_cdf is Material.threshold_cdf and isinstance(
            thresholds, UniformThresholds
        )
        self.thresholds = thresholds
        #: last secant slopes of the held and the cavitated droplet's residual (None: not yet)
        self.slopes = [None, None]

    def c_sat(self, t: float) -> float:
        """c_sat(t) of the protocol (piecewise linear between its breakpoints, constant outside)."""
        times, values = self._times, self._values
        if t <= times[0]:
            return values[0]
        if t >= times[-1]:
            return values[-1]
        k = bisect.bisect_right(times, t) - 1
        t0, t1 = times[k], times[k + 1]
        return values[k] + (t - t0) * (values[k + 1] - values[k]) / (t1 - t0)

    def held_params(self, c_sat: float) -> np.ndarray:
        """The constants of :func:`_held` at this c_sat."""
        hp = self._hp.copy()
        hp[0] = c_sat
        return hp

    def contents(self, c: np.ndarray, t: float) -> np.ndarray:
        """Material per volume of each cell at time t (1/nu): c, plus the uptake's h(c)."""
        if not self.uptake:
            return c
        out = np.empty_like(c)
        _contents(c, self.held_params(self.c_sat(t)), out)
        return out

    def c_eq(self, R: float, cavitated: bool, c_sat: float) -> float:
        """Eq. [Phi_eq] at the law's pressure (:func:`~elastocav.reduced.dynamics.boundary_concentration`)."""
        P = self._broken(R, self.P_cav) if cavitated else self._intact(R, self.P_cav)
        return c_sat * math.exp(P / self.kT)

    def crossings(self, c: np.ndarray, volumes: np.ndarray, c_sat: float) -> float:
        """Expected threshold crossings in the cell (Eq. [Cummulative_distribution])."""
        if self.uniform:
            th = self.thresholds
            return _crossings(c, volumes, c_sat, self.kT, self.p.m, th.low, th.width)
        return compute_crossings(c, volumes, c_sat, self.p)

    def step(self, state, cavitated, dt, previous, R_guess):
        """(new state or None, cavitates); see CellStepper._step. A state is the tuple
        ``(t, c, R, M, faces, volumes)``: the grid travels with it.

        The secant starts at ``R_guess`` (the extrapolation of the last radii to the new time)
        instead of the old radius, with the last step's secant slope: the iterations stop at the
        stepper's tolerance, so this changes R only in the last bits, and it saves about a third
        of the field solves."""
        p, L, n = self.p, self.L, self.n_cells
        t, c, R_n, M_n, faces_n, vol_n = state
        t_new = t + dt
        c_sat = self.c_sat(t_new)
        w_n = self.contents(c, t)  # what the old levels hold (c itself without uptake)
        if previous is None:
            a0, a1, a2 = compute_bdf_coefficients(dt, None)
            w_m, faces_m, vol_m, M_m, bdf2 = w_n, faces_n, vol_n, 0.0, False
        else:
            prev, dt_prev = previous
            a0, a1, a2 = compute_bdf_coefficients(dt, dt_prev)
            w_m, M_m, faces_m, vol_m, bdf2 = prev[1], prev[3], prev[4], prev[5], True
            w_m = self.contents(w_m, prev[0])
        uptake, hp = self.uptake, self.held_params(c_sat)
        vol, D = self.vol, p.D
        empty = np.empty
        if not cavitated:

            def residual(R):
                out = (empty(n), empty(n + 1), empty(n))
                loss = field_step(
                    w_n, faces_n, vol_n, w_m, faces_m, vol_m, bdf2, R, L, 0.0, dt, D, a0, a1, a2,
                    True, vol * R**3, M_n, M_m, *out, uptake, hp, c,
                )  # fmt: skip
                if loss != loss:  # NaN: a vanishing pivot
                    raise FloatingPointError
                return self.c_eq(R, False, c_sat) - out[0][0], (loss, *out)

            g0, out0 = residual(R_guess)
            slope = self.slopes[0]
            if slope is None:  # the stepper's first guess (CellStepper._step)
                slope = (
                    c_sat
                    * math.exp(self.P_top / p.c_in_kT)
                    * self.P_top
                    / ((p.R_cav - p.ell) * p.c_in_kT)
                )
                slope += a0 * p.c_in * 4.0 * np.pi * R_n**2 / vol_n[0]
            tol = 1e-15 * p.c0
            R, out, ok, slope = _secant(residual, R_guess, g0, out0, R_guess - g0 / slope, tol)
            self.slopes[0] = slope
        else:

            def residual(R):
                c_b = self.c_eq(R, True, c_sat)
                out = (empty(n), empty(n + 1), empty(n))
                loss = field_step(
                    w_n, faces_n, vol_n, w_m, faces_m, vol_m, bdf2, R, L, c_b, dt, D, a0, a1, a2,
                    False, 0.0, 0.0, 0.0, *out, uptake, hp, c,
                )  # fmt: skip
                if loss != loss:
                    raise FloatingPointError
                return vol * R**3 - (loss - a1 * M_n - a2 * M_m) / a0, (loss, *out)

            g0, out0 = residual(R_guess)
            tol = 1e-14 * (M_n + float(np.dot(w_n, vol_n)))
            # else: only the droplet volume responds
            slope = self.slopes[1] or vol * 3.0 * R_guess**2
            R, out, ok, slope = _secant(residual, R_guess, g0, out0, R_guess - g0 / slope, tol)
            self.slopes[1] = slope
        if not ok:
            return None, False
        if not cavitated and R > p.R_cav:
            return None, True
        loss, c_new, faces, volumes = out
        return (t_new, c_new, R, (loss - a1 * M_n - a2 * M_m) / a0, faces, volumes), False


def _secant(residual, R0, g0, out0, R1, tol):
    """The secant iterations of CellStepper._secant: (R, output at R, converged, last secant
    slope or None).

    The iterations stop at the same tolerance as there, so where they start changes R only in
    the last bits; the caller starts the next step's iterations with the slope returned here (the
    residual's slope changes little from one step to the next), which saves about two field
    solves per step.
    """
    if abs(g0) <= tol:
        return R0, out0, True, None
    R1 = max(R1, 0.5 * R0)
    slope = None
    for _ in range(2, 60):
        g1, out1 = residual(R1)
        if abs(g1) <= tol or abs(R1 - R0) <= 1e-15 * R1:
            return R1, out1, True, slope
        if g1 == g0:
            break
        slope = (g1 - g0) / (R1 - R0)
        R2 = R1 - g1 / slope
        if not (math.isfinite(R2) and R2 > 0.0):
            break
        R0, g0 = R1, g1
        R1 = R2
    return R1, None, False, None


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
    L = float(cell_radius(n))
    compile_kernels()
    cell = _Cell(params, protocol, L, int(n_cells), uptake)
    return _run(cell, params, protocol, t_end, rtol, n)


def _run(cell: _Cell, p: Parameters, protocol: CoolingProtocol, t_end, rtol, n) -> FastCellRun:
    """The time loop of :func:`~elastocav.reduced.loop.run_time_loop` with the trace observer's
    crossing count (module docstring)."""
    L, n_cells = cell.L, cell.n_cells
    dt_max = t_end / 50.0
    dt_event = 1e-5 * t_end
    dt_after = 1e-3 * p.R_cav**2 / p.D
    dt = 1e-3 * min(t_end, L * L / p.D)
    state = (
        0.0,
        np.full(n_cells, p.c0),
        p.ell,
        p.c_in * FOUR_PI_OVER_3 * p.ell**3,
        *_new_grid(p.ell, L, n_cells),
    )
    cavitated, t_cav = False, math.nan
    targets = np.unique(np.concatenate([protocol.breakpoints[0], [t_end]]))
    targets = targets[(targets > 0.0) & (targets <= t_end)]
    N_max = cell.crossings(state[1], state[5], cell.c_sat(0.0))
    times, radii = [0.0], [p.ell]
    history = [state]
    steps = rejected = k = 0
    stop_reason = "t_end reached"
    while state[0] < t_end:
        t = state[0]
        while k < len(targets) and targets[k] <= t * (1 + 1e-14):
            k += 1
        t_next = targets[k] if k < len(targets) else t_end
        dt = min(dt, dt_max)
        landing = t + dt >= t_next * (1 - 1e-12)
        step_dt = t_next - t if landing else dt
        previous = None
        if len(history) >= 2:
            previous = (history[-2], history[-1][0] - history[-2][0])
        # the extrapolation of the last states to the new time: the error estimate's prediction,
        # and the secant's start
        R_guess = R_pred = state[2]
        if len(history) >= 2:
            recent = history[-3:]
            w = _lagrange_weights([h[0] for h in recent], t + step_dt)
            R_guess = R_pred = sum(wk * h[2] for wk, h in zip(w, recent, strict=True))
            if not R_guess > 0.0:
                R_guess = state[2]
        try:
            new, cavitates = cell.step(state, cavitated, step_dt, previous, R_guess)
        except (FloatingPointError, ZeroDivisionError, OverflowError):
            new, cavitates = None, False
        if cavitates:
            if step_dt > dt_event:
                rejected += 1
                dt = max(step_dt / 4.0, dt_event)
                continue
            cavitated, t_cav = True, t
            history = [state]
            dt = dt_after
            continue
        if new is None:
            rejected += 1
            dt = step_dt / 4.0
            if dt < 1e-12 * max(t_end, 1.0):
                stop_reason = "step size underflow"
                break
            continue
        factor = _MAX_GROWTH
        if len(history) >= 2:
            err, order = _error_estimate(recent, new, w, R_pred)
            if err > rtol:
                rejected += 1
                dt = step_dt * max(0.2, 0.9 * (rtol / err) ** (1.0 / order))
                continue
            factor = min(_MAX_GROWTH, max(0.2, 0.9 * (rtol / max(err, 1e-300)) ** (1.0 / order)))
        history = [*history[-2:], new]
        state = new
        steps += 1
        dt = max(dt, step_dt * factor) if landing else step_dt * factor
        times.append(new[0])
        radii.append(new[2])
        N_max = max(N_max, cell.crossings(new[1], new[5], cell.c_sat(new[0])))
    return FastCellRun(
        n=float(n),
        L=L,
        times=np.asarray(times),
        R=np.asarray(radii),
        N_max=float(N_max),
        t_cav=t_cav,
        steps=steps,
        rejected=rejected,
        stop_reason=stop_reason,
    )


def _error_estimate(history, new, w, R_pred) -> tuple[float, int]:
    """:func:`~elastocav.reduced.loop._error_estimate` on tuples, with the extrapolation weights
    ``w`` of ``history`` at the new time and the extrapolated radius ``R_pred``."""
    count = len(history)
    c2 = history[2][1] if count == 3 else history[0][1]
    w2 = w[2] if count == 3 else 0.0
    err_c = _relative_deviation(new[1], history[0][1], history[1][1], c2, w[0], w[1], w2, count)
    err_R = abs(new[2] - R_pred) / new[2]
    if count >= 3:
        return 0.25 * max(err_c, err_R), 3
    return 0.5 * max(err_c, err_R), 2


def _lagrange_weights(ts: list, t: float) -> list:
    """:func:`~elastocav.reduced.loop._extrapolation_weights` on a short list of floats."""
    w = []
    for j, tj in enumerate(ts):
        wj = 1.0
        for k, tk in enumerate(ts):
            if k != j:
                wj *= (t - tk) / (tj - tk)
        w.append(wj)
    return w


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
):
    """Root in log n of log max_t N (module docstring): (n, its run, runs used, the last slope
    d log N / d log n)."""
    compile_kernels()
    protocol = CoolingProtocol.from_parameters(params)
    t_final = protocol.t_final
    runs: dict[float, FastCellRun] = {}
    n_hi = min(params.m, max_density(params))
    hi = math.log(n_hi)

    def f(x: float) -> float:
        if x not in runs:
            n = math.exp(x)
            cell = _Cell(params, protocol, float(cell_radius(n)), n_cells, uptake)
            run = _run(cell, params, protocol, t_final, rtol, n)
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
        if abs(fx) <= _LOG_N_XTOL * steepness:
            return math.exp(x), runs[x], len(runs), _slope(recent, x)
        if below is not None and above is not None:
            if above[0] - below[0] <= _LOG_N_XTOL:  # bracketed to the tolerance
                x = min((below, above), key=lambda point: abs(point[1]))[0]
                return math.exp(x), runs[x], len(runs), _slope(recent, x)
            bracketed_runs += 1
            if bracketed_runs > _BRACKETED_RUNS:
                # log N is not smooth at this level (the adaptive steps of nearby densities
                # differ: about 1e-3 at br42); brentq finds a sign change as the standard does
                x = brentq(f, below[0], above[0], xtol=_LOG_N_XTOL, rtol=1e-12)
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

    Raises:
        NoCavitationError: when even the softest droplet never cavitates.
        ValueError: for arguments outside their ranges, when no density gives one crossing, or
            when a cell run does not finish.
    """
    start = time.perf_counter()
    _check(params, n_cells, rtol)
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
        n, run, calls, slope = _root(params, int(n_cells), rtol, n_start, bar, uptake)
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
            n_coarse = _root(params, coarse, coarse_rtol, n, None, uptake)[0]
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
