"""compute_equilibrium and compute_fluxes (validation/dynamics.py), shared by both 3D integrators,
against hand-written formulas of Eq. [Phi_eq], Eq. [Breakage_model], Eq. [NeoHookean_model] and
Eq. [radial_dynamics] (issue 12: they had no direct test, and replacing exp(P/c_in kT) by its
linearisation 1 + P/c_in kT survived the whole suite)."""

import math

import numpy as np
import pytest

from elastocav import Parameters
from elastocav.geometry import sphere_volume
from elastocav.kinetics import growth_rate
from elastocav.validation.dynamics import compute_equilibrium, compute_fluxes


def test_breakage_equilibrium_is_the_exponential_law():
    p = Parameters()  # ell = 0.1, R_cav = 1, P_inf = 155 kPa, c_in kT = 11 MPa
    kT, c_sat = 11e6, 0.06
    R = np.array([0.05, 0.55, 1.0, 2.0])
    thresholds = np.array([186e3, 3e6, 186e3, 3e6])  # 3 MPa: exp and 1 + x differ by 1.2 %
    c_eq, dc_dV = compute_equilibrium(R, thresholds, c_sat, p)
    # by hand: below ell no pressure; on the ramp P = P_cav (R - ell)/(R_cav - ell); broken: P_inf
    P = [0.0, 3e6 * 0.45 / 0.9, 186e3, 155e3]
    expected = [c_sat * math.exp(x / kT) for x in P]
    slope = [0.0, 3e6 / 0.9, 186e3 / 0.9, 0.0]  # dP/dR; R = R_cav is still on the ramp
    expected_d = [
        e * s / (kT * 4 * math.pi * r**2) for e, s, r in zip(expected, slope, R, strict=True)
    ]
    # same formula, different rounding: 1e-14
    assert c_eq == pytest.approx(expected, rel=1e-14)
    assert dc_dV == pytest.approx(expected_d, rel=1e-14)


def test_equilibrium_derivative_is_the_derivative_in_volume():
    """dc_eq/dV by central differences in V (step 1e-6 relative: truncation ~1e-12, round-off ~1e-10)."""
    p = Parameters()
    R = np.array([0.3, 0.7])
    th = np.array([2e5, 2e6])
    V = sphere_volume(R)
    h = 1e-6 * V
    up, _ = compute_equilibrium(np.cbrt(3 * (V + h) / (4 * math.pi)), th, 0.06, p)
    down, _ = compute_equilibrium(np.cbrt(3 * (V - h) / (4 * math.pi)), th, 0.06, p)
    _, dc_dV = compute_equilibrium(R, th, 0.06, p)
    assert dc_dV == pytest.approx((up - down) / (2 * h), rel=1e-7)


def test_neo_hookean_equilibrium_is_the_exponential_law():
    p = Parameters(pressure_law="neo-hookean", E=3e6)  # 2.5 MPa at large R: far from linear
    kT, c_sat = 11e6, 0.05
    R = np.array([0.09, 0.2, 5.0])
    ell = np.array([0.1, 0.1, 0.101])
    c_eq, _ = compute_equilibrium(R, ell, c_sat, p)
    P = [
        0.0,
        3e6 * (5 / 6 - 2 / 3 * 0.5 - 0.5**4 / 6),
        3e6 * (5 / 6 - 2 / 3 * (0.101 / 5) - (0.101 / 5) ** 4 / 6),
    ]
    assert c_eq == pytest.approx([c_sat * math.exp(x / kT) for x in P], rel=1e-14)


def test_explicit_flux_is_the_diffusion_limited_growth_law():
    """theta = 0, no self-field: q = c_in 4 pi R^2 dR/dt with dR/dt of Eq. [radial_dynamics]
    (elastocav.kinetics.growth_rate, an independent implementation)."""
    R = np.array([0.2, 1.0, 7.0])
    c_read, c_eq = np.array([0.07, 0.06, 0.05]), np.array([0.065, 0.061, 0.049])
    q = compute_fluxes(R, c_read, c_eq, np.ones(3), 0.0, D=50.0, c_in=1.0, h=5.0, dt=0.3, theta=0)
    assert q == pytest.approx(
        4 * math.pi * R**2 * growth_rate(R, c_read, c_eq, 50.0, 1.0), rel=1e-14
    )


def test_implicit_flux_uses_the_end_of_step_equilibrium_and_the_self_field():
    """theta = 1: q = 4 pi D R (c_read + q g/(D h) - c_eq(V + q dt/c_in)), c_eq linearised in V:
    the returned q solves this implicit relation (checked as a residual, to round-off)."""
    D, c_in, h, dt, g = 50.0, 1.0, 5.0, 0.7, 0.03
    R = np.array([0.5, 2.0])
    c_read, c_eq, dc_dV = np.array([0.07, 0.06]), np.array([0.065, 0.061]), np.array([2e-3, 1e-4])
    q = compute_fluxes(R, c_read, c_eq, dc_dV, g, D=D, c_in=c_in, h=h, dt=dt, theta=1.0)
    c_end = c_eq + dc_dV * q * dt / c_in
    rhs = 4 * math.pi * D * R * (c_read + q * g / (D * h) - c_end)
    assert q == pytest.approx(rhs, rel=1e-13)


class _ConstantSaturation:
    def __init__(self, value):
        self.value = value

    def c_sat(self, t):
        return self.value


def _equilibrium_deviation(config, t_end):
    """Two broken droplets at constant c_sat in a closed box, run to t_end: (V - V_eq) / growth."""
    from elastocav.validation import Box, Droplets, simulate_droplets

    params = Parameters(R_cav=0.5)
    c_sat = 0.054
    c_eq = c_sat * math.exp(params.P_inf / params.c_in_kT)
    box = Box(length=32.0, spacing=2.0)
    droplets = Droplets(
        positions=[[16.0, 16.0, 16.0], [5.0, 9.0, 20.0]], thresholds=[params.P_cav_min] * 2
    )
    res = simulate_droplets(
        params,
        box,
        droplets,
        t_end=t_end,
        save_times=[0.0, t_end],
        protocol=_ConstantSaturation(c_sat),
        c_initial=c_eq + 0.002,
        initial_radii=1.0,
        config=config,
    )
    # the field sums c h^3 over all cells (compute_material), so the droplets hold the rest
    V_eq = (res.diagnostics["material_initial"] - c_eq * box.volume) / params.c_in
    growth = V_eq - sphere_volume(res.radii[0]).sum()
    return (sphere_volume(res.final_radii).sum() - V_eq) / growth


@pytest.mark.parametrize("integrator", ["fast", "etd2"])
def test_3d_run_relaxes_to_the_equilibrium_of_eq_phi_eq(integrator):
    """Physics of a whole 3D run: at constant c_sat two broken droplets in a closed box absorb the
    excess until the dilute phase is at c_eq(P_inf) = c_sat exp(P_inf/(c_in kT)) everywhere; with
    material conserved, that fixes their final volume. Measured deviation, relative to the growth,
    at 800 s with the default step control: 1.5e-12 (fast), 2.7e-14 (etd2); the physical relaxation
    time is ~8 s, so only round-off is left; allowed 1e-9. The linearised c_eq (1 + P/c_in kT) would
    leave 5.5e-6 more in every um^3 of solution: 4 % of the droplets' growth here (issue 12: this
    mutation survived every 3D simulation test)."""
    from elastocav.validation import SolverConfig

    deviation = _equilibrium_deviation(SolverConfig(integrator=integrator), 800.0)
    assert abs(deviation) < 1e-9, deviation


def test_etd2_equilibrium_does_not_depend_on_the_step():
    """Was a strict xfail: at dt_max = 10 s etd2 settled 0.66 % of the growth short (a stage
    2-cycle of the self-field: at D dt/h^2 >> 1 the field read in a stage holds the steady
    self-field of the LAST stage's sink, not of the current flux; the steady-g coupling then
    over-corrects by beta/(1 - beta) ~ 0.9 per stage). Fixed by the carried self-field of the
    etd2 stepper (validation/steppers.py); measured now 7e-15, same bound as the default step."""
    from elastocav.validation import SolverConfig

    deviation = _equilibrium_deviation(SolverConfig(integrator="etd2", dt_max=10.0), 800.0)
    assert abs(deviation) < 1e-9, deviation
