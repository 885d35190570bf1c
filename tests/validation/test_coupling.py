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

from elastocav import Parameters, get_preset
from elastocav.validation import Box, Droplets, SolverConfig, sample_droplets, simulate_droplets

XI_CUBIC = 2.837297


class ConstantSaturation:
    """A cooling protocol that does not cool: c_sat(t) = value."""

    def __init__(self, value):
        self.value = value

    def c_sat(self, t):
        return self.value


def single_droplet_error(h, integrator, coupling):
    params = Parameters(R_cav=0.5)  # R(0) = 1 um is cavitated: P = P_inf for all t
    c_sat, excess, L = 0.054, 0.002, 32.0
    c_eq = c_sat * math.exp(params.P_inf / params.c_in_kT)
    droplets = Droplets(positions=[[L / 2] * 3], thresholds=[params.P_cav_min])
    times = np.linspace(0.0, 5.0, 51)
    res = simulate_droplets(
        params,
        Box(length=L, spacing=h),
        droplets,
        t_end=5.0,
        save_times=times,
        protocol=ConstantSaturation(c_sat),
        c_initial=c_eq + excess,
        initial_radii=1.0,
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
