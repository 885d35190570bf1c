"""Physics of the cell model as pure functions of state, time and parameters.

* :func:`boundary_concentration` -- c at the droplet interface, Eq. [Phi_eq] with the law's
  pressure before cavitation (Breakage: the ramp of Eq. [Breakage_model]) and after (P_inf);
* :func:`solve_field_step` -- one implicit (BDF2 or backward-Euler) step of radial diffusion
  (Eq. [dilute_field_dynamics] in spherical symmetry) on a grid whose faces may move, finite volume
  and conservative;
* :func:`compute_held_material` -- material held by the sub-cavitation droplets (optional uptake);
* :func:`compute_crossing_density` / :func:`compute_crossings` -- expected number of sub-cavitation
  droplets whose threshold is exceeded (Eq. [Cummulative_distribution]).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import get_lapack_funcs

from elastocav.geometry import FOUR_PI_OVER_3, shell_volume
from elastocav.kinetics import equilibrium_concentration
from elastocav.parameters import Parameters
from elastocav.theory.density import cumulative_threshold_distribution

from .grid import compute_centres, compute_shell_volumes

__all__ = [
    "boundary_concentration",
    "compute_bdf_coefficients",
    "compute_crossing_density",
    "compute_crossings",
    "compute_held_material",
    "make_held_material",
    "solve_field_step",
]

_GTTRF, _GTTRS = get_lapack_funcs(("gttrf", "gttrs"), dtype=np.float64)  # tridiagonal LU, LAPACK


def _solve_refined(lower, diag, upper, rhs, apply, target):
    """Solve the tridiagonal system, then one step of iterative refinement.

    The system is ``apply(x) = target``; ``(lower, diag, upper)`` and ``rhs`` are its matrix form
    (``rhs`` = ``target`` plus the boundary terms). ``apply(x)`` evaluates the operator in flux form (differences of neighbouring values times the
    coefficients), whose rounding error is relative to those differences rather than to x itself.
    The refinement therefore cuts the residual -- and with it the material the solve creates or
    destroys -- from eps |A| |x| (which for large dt D/h^2 reaches 1e-12 of the total per step) to
    round-off of the fluxes.
    """
    dl, d, du, du2, ipiv, info = _GTTRF(lower, diag, upper)
    if info != 0:
        raise np.linalg.LinAlgError(f"tridiagonal factorisation failed (gttrf info={info})")
    x, info = _GTTRS(dl, d, du, du2, ipiv, rhs)
    residual = target - apply(x)
    dx, info = _GTTRS(dl, d, du, du2, ipiv, residual)
    return x + dx


def boundary_concentration(
    R: float, cavitated: bool, c_sat: float, params: Parameters, P_cav: float
) -> float:
    r"""Concentration at the surface of the central droplet of radius ``R`` (um), Eq. [Phi_eq].

    The pressures are the law's (``params.material``: ``intact_pressure`` before cavitation,
    ``broken_pressure`` after; ``P_cav`` is the droplet's per-droplet parameter); for Neo-Hookean
    both are Eq. [NeoHookean_model]. For Breakage, before cavitation the pressure is the ramp
    :math:`P_\mathrm{cav}(R-\ell)/(R_\mathrm{cav}-\ell)` (0 below ell), *continued* beyond R_cav so
    that the droplet's equation stays smooth while the step solver looks for its radius; the caller
    declares cavitation when the radius passes R_cav. After cavitation the pressure is
    :math:`P_\infty` (Eq. [Breakage_model], R > R_cav).
    """
    material = params.material
    P = material.broken_pressure(R, P_cav) if cavitated else material.intact_pressure(R, P_cav)
    return float(equilibrium_concentration(P, c_sat, params.c_in_kT))


def compute_bdf_coefficients(dt: float, dt_previous: float | None) -> tuple[float, float, float]:
    r"""Coefficients (a0, a1, a2) of the multistep formula for du/dt = f.

    .. math:: a_0 u^{n+1} + a_1 u^n + a_2 u^{n-1} = \Delta t\, f^{n+1}


    Backward Euler (1, -1, 0) without a previous step, else variable-step BDF2 with
    :math:`\omega = \Delta t/\Delta t_\mathrm{prev}`:
    :math:`((1+2\omega)/(1+\omega), -(1+\omega), \omega^2/(1+\omega))`. They sum to zero, which is
    what makes the scheme conservative.
    """
    if dt_previous is None:
        return 1.0, -1.0, 0.0
    w = dt / dt_previous
    return (1.0 + 2.0 * w) / (1.0 + w), -(1.0 + w), w * w / (1.0 + w)


def solve_field_step(
    history: tuple,
    faces_new: np.ndarray,
    c_b: float,
    dt: float,
    D: float,
    coefficients: tuple[float, float, float] = (1.0, -1.0, 0.0),
    droplet_history: tuple[float, float] = (0.0, 0.0),
    removed_to: float | None = None,
    held=None,
    c_guess: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    r"""One implicit step (backward Euler or BDF2) of radial diffusion on moving cells.

    Equation: :math:`\partial_t c = D r^{-2}\partial_r(r^2\partial_r c)` (Eq.
    [dilute_field_dynamics] around one droplet). Finite volumes in arbitrary-Lagrangian-Eulerian
    form: the unknowns are the cell contents :math:`u_i = V_i c_i`, and the multistep formula is
    applied to them,

    .. math::
        a_0 u_i^{n+1} + a_1 u_i^n + a_2 u_i^{n-1} = \Delta t\,[F_{i+1} - F_i] + T_{i+1} - T_i .

    Diffusive fluxes :math:`F_f = G_f (c_f - c_{f-1})`, :math:`G_f = 4\pi r_f^2 D/(x_f - x_{f-1})`
    from the neighbouring centres (new grid); the inner face carries the Dirichlet value ``c_b``
    half a cell from the first centre, the outer face (r = L) no flux. Moving faces transfer the
    volume :math:`\delta_f = a_0 V_f^{n+1} + a_1 V_f^n + a_2 V_f^{n-1}` (:math:`V_f = 4\pi r_f^3/3`)
    with the concentration of the donor cell (upwind), :math:`T_f = \delta_f^+ c_f + \delta_f^-
    c_{f-1}`; the same formula for the cell volumes makes a uniform field stay uniform. At the inner
    face the droplet takes the swept volume (and frees volume with ``c_b``). The matrix is an
    M-matrix. Because :math:`a_0 + a_1 + a_2 = 0` and the inner terms telescope, the droplet content
    M obeys :math:`a_0 M^{n+1} + a_1 M^n + a_2 M^{n-1} = \mathrm{loss}` and the total material is
    conserved to round-off.

    Args:
        history: ``((c_n, faces_n),)`` for backward Euler or
            ``((c_n, faces_n), (c_nm1, faces_nm1))`` for BDF2: concentrations (1/nu) and face radii
            (um) of the previous levels.
        faces_new: face radii at the new level (um); the outer face never moves.
        c_b: concentration at the inner face at the new level (1/nu).
        dt: time step (s).
        D: diffusivity (um^2/s).
        coefficients: (a0, a1, a2) from :func:`compute_bdf_coefficients`.
        droplet_history: droplet material (M_n, M_nm1) in 1/nu um^3 (used with ``removed_to``).
        removed_to: if given, the inner face carries no diffusive flux and no transfer; instead the
            first cell gives the droplet exactly what brings its content to ``removed_to`` (a
            droplet held in local equilibrium with the first cell). ``c_b`` is then unused.
        held: optional uptake by sub-cavitation droplets, ``c -> (h, dh/dc)`` at the new level
            (:func:`make_held_material`). The cell contents are then :math:`V (c + h(c))`, the
            history must hold ``c + h`` of the old levels instead of c, transfers carry c + h, and
            the nonlinear system is solved by Newton iterations to round-off.
        c_guess: start of the Newton iterations (default: the last level).

    Returns:
        ``(c_new, loss)``: new concentrations and the combination ``loss`` (1/nu um^3) that went
        from the field into the droplet; the droplet's new content is ``(loss - a1 M_n - a2 M_nm1) /
        a0``.
    """
    a0, a1, a2 = coefficients
    c_n, faces_n = history[0]
    n = c_n.size
    vol_new = compute_shell_volumes(faces_new)
    rhs = -a1 * compute_shell_volumes(faces_n) * c_n
    moved = faces_new is not faces_n
    delta = a0 * _swept(faces_n, faces_new) if moved else np.zeros(n + 1)
    if len(history) > 1:
        c_m, faces_m = history[1]
        rhs -= a2 * compute_shell_volumes(faces_m) * c_m
        if faces_m is not faces_n:
            delta -= a2 * _swept(faces_m, faces_n)
    # the cell volumes in the a0-column follow from the same transfers, so GCL holds exactly
    vol_lhs = a0 * vol_new
    x = compute_centres(faces_new)
    G = np.empty(n + 1)
    G[0] = 4.0 * np.pi * faces_new[0] ** 2 * D / (x[0] - faces_new[0])
    G[1:n] = 4.0 * np.pi * faces_new[1:n] ** 2 * D / np.diff(x)
    G[n] = 0.0
    delta[n] = 0.0
    if removed_to is not None:
        G[0] = 0.0
        delta[0] = 0.0
    sp, sm = np.maximum(delta, 0.0), np.minimum(delta, 0.0)
    Gdt = G * dt
    diag = vol_lhs + Gdt[:-1] + Gdt[1:] - sm[1:] + sp[:-1]
    upper = -Gdt[1:-1] - sp[1:-1]
    lower = -Gdt[1:-1] + sm[1:-1]
    rhs0 = rhs.copy()
    if removed_to is not None:
        M_n, M_m = droplet_history
        loss = a0 * removed_to + a1 * M_n + a2 * M_m
        rhs0[0] -= loss
        c_b = 0.0

    def apply(x):
        # the operator in flux form: cell contents, diffusive fluxes D_f and transfers T_f per face
        left = np.concatenate(([c_b], x))
        flux = np.zeros(n + 1)
        flux[:n] = Gdt[:n] * (x - left[:n]) + sp[:n] * x + sm[:n] * left[:n]
        return vol_lhs * x + flux[:-1] - flux[1:]

    if held is not None:
        return _solve_with_uptake(
            rhs0,
            vol_lhs,
            Gdt,
            sp,
            sm,
            c_b,
            held,
            c_n if c_guess is None else c_guess,
            None if removed_to is None else loss,
        )
    rhs = rhs0.copy()
    if removed_to is None:
        rhs[0] += (Gdt[0] - sm[0]) * c_b
    c_new = _solve_refined(lower, diag, upper, rhs, apply, rhs0)
    if removed_to is not None:
        return c_new, float(loss)
    loss = Gdt[0] * (c_new[0] - c_b) + sp[0] * c_new[0] + sm[0] * c_b
    return c_new, float(loss)


#: Newton iterations allowed for the uptake by sub-cavitation droplets (2-4 are typical).
_NEWTON_MAX = 30


def _solve_with_uptake(rhs0, vol_lhs, Gdt, sp, sm, c_b, held, c_guess, removed_loss):
    """Newton iterations for the contents V (c + h(c)); see :func:`solve_field_step`.

    Returns ``(c, loss)``; raises ``FloatingPointError`` if the iterations do not converge.
    """
    n = vol_lhs.size
    w_b = c_b + float(held(np.array([c_b]))[0][0]) if removed_loss is None else 0.0
    c = np.array(c_guess, dtype=float)
    for _ in range(_NEWTON_MAX):
        h, dh = held(c)
        w = c + h
        left_c = np.concatenate(([c_b], c[:-1]))
        left_w = np.concatenate(([w_b], w[:-1]))
        flux = np.zeros(n + 1)
        flux[:n] = Gdt[:n] * (c - left_c) + sp[:n] * w + sm[:n] * left_w
        residual = rhs0 - (vol_lhs * w + flux[:-1] - flux[1:])
        g = 1.0 + dh
        diag = vol_lhs * g + Gdt[:-1] + Gdt[1:] + (sp[:-1] - sm[1:]) * g
        upper = -Gdt[1:-1] - sp[1:-1] * g[1:]
        lower = -Gdt[1:-1] + sm[1:-1] * g[:-1]
        dl, d, du, du2, ipiv, info = _GTTRF(lower, diag, upper)
        if info != 0:
            raise np.linalg.LinAlgError(f"tridiagonal factorisation failed (gttrf info={info})")
        dc, info = _GTTRS(dl, d, du, du2, ipiv, residual)
        c = c + dc
        if np.max(np.abs(dc)) <= 1e-15 * np.max(np.abs(c)):
            break
    else:
        raise FloatingPointError("Newton iterations for the uptake by small droplets diverged")
    if removed_loss is not None:
        return c, float(removed_loss)
    h, _ = held(c)
    w0 = c[0] + h[0]
    return c, float(Gdt[0] * (c[0] - c_b) + sp[0] * w0 + sm[0] * w_b)


def _swept(faces_from: np.ndarray, faces_to: np.ndarray) -> np.ndarray:
    """Volume 4 pi/3 (b^3 - a^3) swept by each face moving from a to b, without cancellation."""
    return shell_volume(faces_from, faces_to)


def compute_held_material(c, c_sat: float, params: Parameters) -> tuple[np.ndarray, np.ndarray]:
    r"""Material held by the sub-cavitation droplets per unit volume, and its derivative in c.

    A small droplet with threshold :math:`P` sits where the Breakage ramp balances the local driving,
    :math:`P\,(R-\ell)/(R_\mathrm{cav}-\ell) = P^*(c) = c_\mathrm{in}k_\mathrm{B}T\log(c/c_\mathrm{sat})`
    (Eqs. [Phi_eq], [Breakage_model]), i.e. :math:`R = \ell + (R_\mathrm{cav}-\ell)\min(P^*/P, 1)`,
    and :math:`R = \ell` where :math:`P^* \le 0`. Droplets whose threshold is crossed
    (:math:`P \le P^*`) are counted by :func:`compute_crossing_density` and held here at R_cav (their
    growth beyond is the cavitation the cell model counts, not follows). With density m and thresholds
    uniform in :math:`[P_1, P_2] = [P^\mathrm{min}_\mathrm{cav}, P^\mathrm{min}_\mathrm{cav}+\eta]`,

    .. math::
        h(c) = m\,c_\mathrm{in}\frac{4\pi}{3}\left(\frac1\eta\int_{P_1}^{P_2} R(P)^3\,dP
        - \ell^3\right),

    measured from the initial state (all droplets at ell, h = 0), integrated in closed form:
    :math:`\int (\ell + b/P)^3 dP = \ell^3P + 3\ell^2 b\log P - 3\ell b^2/P - b^3/(2P^2)`,
    :math:`b = (R_\mathrm{cav}-\ell)P^*`.

    Returns:
        ``(h, dh/dc)`` arrays like ``c`` (h in 1/nu, i.e. material per um^3; dh/dc dimensionless).
    """
    c = np.asarray(c, dtype=float)
    ell, a, kT = params.ell, params.R_cav - params.ell, params.c_in_kT
    thresholds = params.material.thresholds()
    P1, P2 = thresholds.low, thresholds.high
    P_star = np.maximum(kT * np.log(np.maximum(c, np.finfo(float).tiny) / c_sat), 0.0)
    b = a * P_star
    lo = np.clip(P_star, P1, P2)

    def G(P):
        return ell**3 * P + 3 * ell**2 * b * np.log(P) - 3 * ell * b**2 / P - b**3 / (2 * P**2)

    def dG_db(P):
        return 3 * ell**2 * np.log(P) - 6 * ell * b / P - 3 * b**2 / (2 * P**2)

    mean_R3 = (params.R_cav**3 * (lo - P1) + G(P2) - G(lo)) / thresholds.width
    scale = params.m * params.c_in * FOUR_PI_OVER_3
    h = scale * (mean_R3 - ell**3)
    # d mean_R3 / dP*: the terms from the moving limit lo cancel (R(lo) = R_cav on both sides)
    dmean = a * (dG_db(P2) - dG_db(lo)) / thresholds.width
    dh = np.where(P_star > 0.0, scale * dmean * kT / np.maximum(c, np.finfo(float).tiny), 0.0)
    return h, dh


def make_held_material(params: Parameters, c_sat: float):
    """Return the callable c -> (h, dh/dc) of :func:`compute_held_material` at this c_sat."""

    def held(c):
        return compute_held_material(c, c_sat, params)

    return held


def compute_crossing_density(c: np.ndarray, c_sat: float, params: Parameters) -> np.ndarray:
    r"""Expected density (1/um^3) of small droplets whose cavitation threshold is exceeded at c.

    A droplet with threshold :math:`P_\mathrm{cav}` cavitates where :math:`c >
    c_\mathrm{eq}(P_\mathrm{cav})` (Eq. [Phi_eq]), i.e. where :math:`P_\mathrm{cav} < P^*(c) =
    c_\mathrm{in}k_\mathrm{B}T\log(c/c_\mathrm{sat})`. With thresholds uniform in
    :math:`[P^\mathrm{min}_\mathrm{cav}, P^\mathrm{min}_\mathrm{cav}+\eta]` (Eq.
    [Cummulative_distribution], capped at 1):

    .. math::
        m\,\mathcal F = m \min\!\left(1, \max\!\left(0,
        \frac{P^*(c) - P^\mathrm{min}_\mathrm{cav}}{\eta}\right)\right)
    """
    c = np.maximum(c, np.finfo(float).tiny)
    return params.m * cumulative_threshold_distribution(c, c_sat, params)


def compute_crossings(
    c: np.ndarray, volumes: np.ndarray, c_sat: float, params: Parameters
) -> float:
    """Expected number of threshold crossings in the cell: sum over cells of m F(c_i) V_i."""
    return float(np.dot(compute_crossing_density(c, c_sat, params), volumes))
