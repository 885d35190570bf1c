"""The sphere coupling converges under grid refinement; the paper's point sink does not.

(a) One cavitated droplet (constant pressure P_inf, constant c_sat) at the centre of a no-flux cube
of side L -- by mirror symmetry the same as a periodic array of period L.
Quasi-statically its flux is

    q = 4 pi D R (cbar - c_eq) / (1 - xi R / L),   xi = 2.837297 (Hasimoto, cubic lattice),

with cbar(t) the mean concentration, exact by mass balance. This is the diffusion-limited law
R dR/dt = D (c_inf - c_eq) / c_in with the finite-box correction (9 % for R/L = 1/32), which decays
as the box grows. The box relaxes on L^2 / (4 pi^2 D) = 0.5 s; we compare at t >= 3 s.
"""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.sparse
import scipy.sparse.linalg

from elastocav import Parameters, get_preset
from elastocav.validation import Box, Droplets, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation import coupling as coupling_module
from tests.extras import require

XI_CUBIC = 2.837297


class ConstantSaturation:
    """A cooling protocol that does not cool: c_sat(t) = value."""

    def __init__(self, value):
        self.value = value

    def c_sat(self, t):
        return self.value


def run_broken_droplets(positions, *, L, h, initial_radius, config):
    """Droplets already past R_cav (R_cav = 0.5 um: P = P_inf throughout) in a box at constant
    c_sat = 0.054 with a supersaturation of 0.002 over c_eq(P_inf), for 5 s.

    Returns (params, c_eq, excess, times, result); c_eq is written out here, not taken from the
    package, so the references below stay independent of the code under test.
    """
    params = Parameters(R_cav=0.5)
    c_sat, excess = 0.054, 0.002
    c_eq = c_sat * math.exp(params.P_inf / params.c_in_kT)
    droplets = Droplets(positions=positions, thresholds=[params.P_cav_min] * len(positions))
    times = np.linspace(0.0, 5.0, 51)
    res = simulate_droplets(
        params,
        Box(length=L, spacing=h),
        droplets,
        t_end=5.0,
        save_times=times,
        protocol=ConstantSaturation(c_sat),
        c_initial=c_eq + excess,
        initial_radii=initial_radius,
        config=config,
    )
    return params, c_eq, excess, times, res


def single_droplet_error(h, integrator, coupling):
    L = 32.0
    params, c_eq, excess, times, res = run_broken_droplets(
        [[L / 2] * 3],
        L=L,
        h=h,
        initial_radius=1.0,
        config=SolverConfig(integrator=integrator, coupling=coupling),
    )
    R = res.radii[:, 0]
    V = 4.0 * math.pi / 3.0 * R**3
    q = params.c_in * np.gradient(V, times)
    c_bar = c_eq + excess - params.c_in * (V - V[0]) / L**3
    predicted = 4.0 * math.pi * params.D * R * (c_bar - c_eq) / (1.0 - XI_CUBIC * R / L)
    late = times >= 3.0
    return np.max(np.abs(q[late] / predicted[late] - 1.0)), res


@pytest.mark.parametrize("h", [4.0, 2.0, 1.0, 0.5])
def test_single_droplet_follows_diffusion_limited_law_fast(h):
    err, res = single_droplet_error(h, "fast", "sphere")
    # 2 %: the bound for h from 4R to R/4 (measured 0.4-0.9 %; the residual is splitting
    # error of the adaptive steps and the O(dt^2) finite differences of V)
    assert err < 0.02
    # 1e-10: exchange moves material between field and droplet exactly; only rounding remains
    assert res.diagnostics["conservation_error"] < 1e-10


@pytest.mark.parametrize("h", [4.0, 2.0])
def test_single_droplet_follows_diffusion_limited_law_explicit(h):
    err, res = single_droplet_error(h, "explicit", "sphere")
    assert err < 0.02  # same bound as the fast integrator (measured 0.2-0.7 %)
    assert res.diagnostics["conservation_error"] < 1e-10


@pytest.mark.slow
@pytest.mark.parametrize("h", [0.25])
def test_single_droplet_finest_grid(h):
    err, _ = single_droplet_error(h, "fast", "sphere")
    assert err < 0.02  # h = R/4, the finest grid the issue asks for


def test_point_sink_misses_the_law():
    # the paper's coupling (point sink, forward Euler) reads its own depletion: 30-40 % too slow
    # at every h (documented failure)
    errors = [single_droplet_error(h, "explicit", "point")[0] for h in (4.0, 1.0)]
    assert min(errors) > 0.2


@pytest.fixture(scope="module")
def refinement():
    """Final cavitated count and mean radius of one Fig. 3 scene (L = 100 um) on several grids."""
    params = get_preset("fig3_breakage")
    droplets = sample_droplets(params, 100.0, rng=3)
    out = {}
    for coupling, spacings in (("sphere", (4.0, 2.5)), ("point", (5.0, 4.0))):
        for h in spacings:
            res = simulate_droplets(
                params,
                Box(length=100.0, spacing=h),
                droplets,
                t_end=params.t_final,
                save_times=[params.t_final],
                config=SolverConfig(coupling=coupling),
            )
            R = res.final_radii
            cav = R > params.R_cav
            out[coupling, h] = (int(cav.sum()), float(R[cav].mean()))
    return out


def test_sphere_coupling_converges_on_a_scene(refinement):
    (n1, r1), (n2, r2) = refinement["sphere", 4.0], refinement["sphere", 2.5]
    assert n1 == n2  # same droplets cavitate (measured 6 on h = 5, 4, 2.5 and 2 um)
    assert abs(r1 / r2 - 1) < 0.01  # 1 %: measured 0.02 % between h = 4 and 2.5 um


def test_point_coupling_does_not_converge_on_a_scene(refinement):
    (_, s1), (_, s2) = refinement["sphere", 4.0], refinement["sphere", 2.5]
    (_, p1), (_, p2) = refinement["point", 5.0], refinement["point", 4.0]
    # the point sink changes its answer with h many times more than the sphere coupling does
    # (measured with forward Euler, the paper's method: mean R 6.66 -> 6.42 um, count 10 -> 11 at
    # h = 5, 4; sphere: 8.19, 6)
    assert abs(p1 / p2 - 1) > 5 * abs(s1 / s2 - 1)
    assert abs(p1 / p2 - 1) > 0.02


# ---------------------------------------------------------------- (b) against a resolved 1D radial
def radial_reference(R0, b, D, c_in, c_eq, c_init, times, nodes=400, stretch=4.0):
    """R(t) of an absorbing sphere (c = c_eq at r = R, c_in dR/dt = D dc/dr) in a reflecting
    sphere of radius b: the sharp-interface limit of Eqs. [radial_dynamics]-[dilute_field_dynamics]
    for one droplet. Landau transform r = R + (b - R) phi(x) with phi(x) = (e^(stretch x) - 1) /
    (e^stretch - 1) (nodes 13x denser at the droplet), central differences, BDF.

    Resolution (R0 = 2, b = 99.3, 300 s): 200 / 400 / 800 nodes give R(300 s) = 7.98762 / 7.98749
    / 7.98746 um, second order: 400 nodes are converged to 4e-6 (relative).
    """
    x = np.linspace(0.0, 1.0, nodes + 1)
    dx = x[1]
    phi = np.expm1(stretch * x) / math.expm1(stretch)
    d1 = stretch * np.exp(stretch * x) / math.expm1(stretch)
    d2 = stretch * d1

    def rhs(t, y):
        R, c = y[0], np.concatenate([[c_eq], y[1:]])
        s = b - R
        cx, cxx = np.zeros_like(c), np.empty_like(c)
        cx[1:-1] = (c[2:] - c[:-2]) / (2 * dx)
        cxx[1:-1] = (c[2:] - 2 * c[1:-1] + c[:-2]) / dx**2
        cxx[-1] = 2 * (c[-2] - c[-1]) / dx**2  # reflecting outer wall (ghost node)
        cr = cx / (s * d1)
        crr = (cxx - cx * d2 / d1) / (s * d1) ** 2
        R_dot = D * (-3 * c[0] + 4 * c[1] - c[2]) / (2 * dx * s * d1[0]) / c_in
        dc = D * (crr + 2.0 / (R + s * phi) * cr) + R_dot * (1 - phi) * cr
        return np.concatenate([[R_dot], dc[1:]])

    n = nodes + 1
    sparsity = scipy.sparse.diags([1.0, 1.0, 1.0], [-1, 0, 1], shape=(n, n)).tolil()
    sparsity[0, :4] = 1.0
    sparsity[:, 0] = 1.0
    y0 = np.concatenate([[R0], np.full(nodes, c_init)])
    sol = scipy.integrate.solve_ivp(
        rhs,
        (0.0, times[-1]),
        y0,
        method="BDF",
        t_eval=times,
        jac_sparsity=sparsity,
        rtol=1e-9,
        atol=1e-13,
    )
    return sol.y[0]


@pytest.mark.parametrize("h", [8.0, 4.0, 2.5])
def test_single_droplet_matches_resolved_radial_reference(h):
    """R0 = 2 um in a 160 um no-flux box, c_eq fixed, 300 s (issue 10: within 0.5 %)."""
    params = Parameters(R_cav=0.5)  # cavitated from the start: P = P_inf, c_eq constant
    L, c_sat, excess = 160.0, 0.01, 0.002
    c_eq = c_sat * math.exp(params.P_inf / params.c_in_kT)
    times = np.linspace(0.0, 300.0, 7)
    res = simulate_droplets(
        params,
        Box(length=L, spacing=h),
        Droplets(positions=[[L / 2] * 3], thresholds=[params.P_cav_min]),
        t_end=300.0,
        save_times=times,
        protocol=ConstantSaturation(c_sat),
        c_initial=c_eq + excess,
        initial_radii=2.0,
    )
    # the sphere of the box's volume: its cell correction 9R/(5b) = 2.90 R/L differs from the
    # cube's 2.84 R/L (Hasimoto) by 0.06 R/L <= 0.3 % in the flux at R = 8 um, < 0.1 % in R
    b = L * (3.0 / (4.0 * math.pi)) ** (1.0 / 3.0)
    R_ref = radial_reference(2.0, b, params.D, params.c_in, c_eq, c_eq + excess, times)
    err = np.max(np.abs(res.radii[1:, 0] / R_ref[1:] - 1.0))
    # 0.5 % (issue 10). Measured max |R/R_ref - 1| over t = 50-300 s with the default etd2:
    # 0.32 / 0.26 / 0.27 % at h = 8 / 4 / 2.5 um (explicit Euler: 0.33 / 0.23 % at h = 8 / 4; etd2
    # at tol 1e-4: 0.30 / 0.25 %); the 0.41 % and the 0.51 % at h = 8 recorded before were the first-order
    # 'fast' integrator's time error. c_eq/c_in = 0.01 keeps the point model's field inside the droplet volume
    # (c_eq V, which the sharp reference excludes) below 0.05 % of the absorbed material.
    assert err < 0.005, f"h = {h}: max |R/R_ref - 1| = {err:.2e}"


# ---------------------------------------------------------------- (c) two droplets at close range
def droplet_pair_error(coupling, width_radii, separation=8.0, h=4.0, L=64.0, far_field=False):
    """Two equal droplets closer than their kernels' reach, centred in a no-flux cube.

    By mirror symmetry the cube is a periodic array (period L) of the pair, so quasi-statically

        q = 4 pi D R (cbar - c_eq) / (1 + R / r - 2 xi R / L)

    (each droplet sees its partner's point field q / (4 pi D r) and the images of both,
    -xi q / (4 pi D L) each; the neglected lattice terms are O(r^2 / L^3) ~ 1e-3 of the flux).
    """
    centre = np.array([L / 2, L / 2, L / 2 + 0.3])
    offset = np.array([separation / 2, 0.0, 0.0])
    params, c_eq, excess, times, res = run_broken_droplets(
        [centre - offset, centre + offset],
        L=L,
        h=h,
        initial_radius=2.0,
        config=SolverConfig(
            coupling=coupling, kernel_width_radii=width_radii, far_field_correction=far_field
        ),
    )
    R = res.radii.mean(axis=1)
    np.testing.assert_allclose(res.radii[:, 0], res.radii[:, 1], rtol=1e-9)  # symmetric pair
    V = 4.0 * math.pi / 3.0 * R**3
    q = params.c_in * np.gradient(V, times)
    c_bar = c_eq + excess - 2 * params.c_in * (V - V[0]) / L**3
    denom = 1.0 + R / separation - 2.0 * XI_CUBIC * R / L
    predicted = 4.0 * math.pi * params.D * R * (c_bar - c_eq) / denom
    late = times >= 3.0  # the box relaxes on L^2 / (4 pi^2 D) = 2 s
    return np.max(np.abs(q[late] / predicted[late] - 1.0))


@pytest.mark.parametrize("width_radii", [1.2, 3.0])
def test_droplet_pair_follows_point_sink_pair(width_radii):
    err = droplet_pair_error("sphere", width_radii)
    # 3 %: measured 2.0 / 1.1 % (width 1.2 / 3 R; h = 2 um: 2.2 / 1.2 %). Flux errors of this
    # size also appear with no pair term at all (r = 20 um, no overlap: -1.6 ... +2.8 % for
    # growth tolerances 0.01 and 0.002): the fast integrator's splitting error in dV/dt, not
    # the coupling. The self-only coupling misses by 5.7-11 % (next test).
    # Run with the kernel-average read (far_field_correction=False): this tests the overlap
    # correction's pair term. With the far-field correction (the default) the same runs give
    # 3.1 / 2.1 % (measured 2026-12-18): q is 0.5-1 % higher over the whole window t = 3-5 s,
    # where the flux still relaxes (2.1 % -> 0.55 % without it); the reference is quasi-static
    # and the far-field rate filter (T = 3 m2/D = 2-11 s here) reads the droplets' own starting
    # depletion as a far-field trend. Not resolved: which of the two is nearer the sharp
    # point-droplet transient is not known (no transient reference here).
    assert err < 0.03, f"width {width_radii} R: {err:.3f}"


def test_droplet_pair_without_overlap_correction_misses_it():
    # the self-only coupling reads the partner through the smoothed kernel-kernel potential,
    # weaker than 1/(4 pi D r): the pair grows too fast, by 5.7 / 11 % (width 1.2 / 3 R)
    errors = [droplet_pair_error("sphere_self", w) for w in (1.2, 3.0)]
    assert min(errors) > 0.045


def test_compiled_flux_solve_equals_the_scipy_one_and_the_direct_solve():
    # a flux system like the overlap correction's: diagonal h/(4 pi R) - g ~ 0.1-0.3, pair
    # couplings ~ 0.01 between random partners (duplicate (i, j) entries: a droplet and an image)
    require("numba")
    rng = np.random.default_rng(3)
    n, pairs = 200, 1200
    i, j = rng.integers(0, n, pairs), rng.integers(0, n, pairs)
    i, j = i[i != j], j[i != j]
    c = rng.uniform(0.0, 0.02, len(i))
    diagonal = rng.uniform(0.1, 0.3, n)
    b = rng.normal(size=n)
    # the compiled solve stores each pair once and applies it both ways (C is symmetric)
    li, lj = i.astype(np.int32), j.astype(np.int32)
    C = scipy.sparse.csr_matrix((np.r_[c, c], (np.r_[i, j], np.r_[j, i])), shape=(n, n))
    direct = scipy.sparse.linalg.spsolve((scipy.sparse.diags(diagonal) - C).tocsc(), b)
    compiled, done = coupling_module._cg_compiled(diagonal, li, lj, c, b, 1e-13, 100)
    reference, done_ref = coupling_module._cg_numpy(diagonal, C, b, 1e-13, 100)
    assert done and done_ref
    # 1e-11: both stop at a preconditioned residual of 1e-13 relative to q; the error is at most
    # that times the condition number of diag^-1 A (~3 here: spectral radius of diag^-1 C ~0.5)
    np.testing.assert_allclose(compiled, direct, rtol=0, atol=1e-11 * np.abs(direct).max())
    np.testing.assert_allclose(reference, direct, rtol=0, atol=1e-11 * np.abs(direct).max())


def test_kernel_groups_reuse_self_potentials_only_where_widths_did_not_change():
    # DropletCoupling._build keeps each droplet's self-potential per width: after droplets of
    # a bin widen, every group's g must be the quadrature of that group's own kernels
    from elastocav.validation import kernels

    rng = np.random.default_rng(11)
    box = Box(length=60.0, spacing=4.0)
    x = rng.uniform(0, 60.0, (40, 3))
    radii = rng.uniform(3.0, 4.0, 40)  # wide kernels (1.5 R > h), a few window bins
    coupling = coupling_module.DropletCoupling(x, box, coupling_module.Coupling.SPHERE)
    coupling.groups(radii)
    radii = radii.copy()
    radii[[3, 17]] *= 1.2  # two droplets move up the width ladder; their bins are rebuilt
    for gr in coupling.groups(radii):
        # 1e-14: the same quadrature per kernel; in another batch BLAS may round differently
        np.testing.assert_allclose(gr.g, kernels.compute_self_potential(*gr.a), rtol=1e-14)
