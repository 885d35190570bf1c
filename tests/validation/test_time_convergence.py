"""Convergence in time and space: the fast integrator (Lie splitting) is first order in its step
control and in dt_max, etd2 (exponential integrator + Rosenbrock) is second order in dt; both are
about first order in the grid spacing h (see the h test for why not second)."""

import math

import numpy as np

from elastocav import Parameters
from elastocav.validation import Box, Droplets, SolverConfig, simulate_droplets


class ConstantSaturation:
    def __init__(self, value):
        self.value = value

    def c_sat(self, t):
        return self.value


def test_fast_integrator_first_order_in_growth_tolerance():
    params = Parameters(R_cav=0.5)
    c_sat = 0.054
    c_eq = c_sat * math.exp(params.P_inf / params.c_in_kT)
    droplets = Droplets(
        positions=[[16.0, 16.0, 16.0], [5.0, 9.0, 20.0]], thresholds=[params.P_cav_min] * 2
    )
    final = {}
    for tol in (0.04, 0.02, 0.01, 0.005, 0.00125):
        res = simulate_droplets(
            params,
            Box(length=32.0, spacing=2.0),
            droplets,
            t_end=10.0,
            save_times=[10.0],
            protocol=ConstantSaturation(c_sat),
            c_initial=c_eq + 0.002,
            initial_radii=1.0,
            config=SolverConfig(
                integrator="fast", growth_tolerance=tol, dt_max=10.0, dt_initial=1e-3
            ),
        )
        final[tol] = res.final_radii
    tols = [0.04, 0.02, 0.01, 0.005]
    errors = [np.abs(final[t] - final[0.00125]).max() for t in tols]
    order = np.polyfit(np.log(tols), np.log(errors), 1)[0]
    # Lie splitting with a step proportional to the tolerance is first order: measured 0.84
    # (the reference at tol/4 of the finest still carries ~ 1/4 of its error, lowering the fit)
    assert 0.6 < order < 1.4
    assert errors[2] < 0.005 * final[0.00125].max()  # default tolerance: < 0.5 % in R (0.13 %)


def run_two_droplets(h, dt, R0, t_end, integrator="fast", **config):
    """Two cavitated droplets (one off-centre, near walls) at constant c_sat, fixed step dt."""
    params = Parameters(R_cav=0.5)
    c_sat = 0.054
    c_eq = c_sat * math.exp(params.P_inf / params.c_in_kT)
    droplets = Droplets(
        positions=[[16.0, 16.0, 16.0], [7.0, 9.0, 23.0]], thresholds=[params.P_cav_min] * 2
    )
    res = simulate_droplets(
        params,
        Box(length=32.0, spacing=h),
        droplets,
        t_end=t_end,
        save_times=[t_end],
        protocol=ConstantSaturation(c_sat),
        c_initial=c_eq + 0.002,
        initial_radii=R0,
        # step control out of the way: every step is dt_max (= dt_initial)
        config=SolverConfig(
            integrator=integrator,
            growth_tolerance=10.0,
            error_tolerance=10.0,
            dt_max=dt,
            dt_initial=dt,
            **config,
        ),
    )
    return res.final_radii


def test_fast_integrator_first_order_in_dt_max():
    ref = run_two_droplets(2.0, 0.025, 1.0, 10.0)
    dts = [0.4, 0.2, 0.1]
    errors = [np.abs(run_two_droplets(2.0, dt, 1.0, 10.0) - ref).max() for dt in dts]
    order = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    # Lie splitting at a fixed step: first order; measured 1.15 (errors 4.6e-3, 2.2e-3, 0.9e-3 um
    # on a growth of 0.6 um; the reference at dt = 0.025 still carries ~ 1/4 of the finest error)
    assert 0.8 < order < 1.4


def test_etd2_is_second_order_in_dt():
    """R0 = 3 um: the kernels are wide (1.5 R > h) and keep their window, so the right-hand side
    is smooth in R. (From R0 = 1 um a kernel switches from the fixed one-cell width to 1.5 R
    during the run, which is continuous but not smooth; the fitted order there is 1.4.)"""
    ref = run_two_droplets(2.0, 0.0125, 3.0, 10.0, "etd2")
    dts = [0.8, 0.4, 0.2, 0.1]
    errors = [np.abs(run_two_droplets(2.0, dt, 3.0, 10.0, "etd2") - ref).max() for dt in dts]
    order, _ = np.polyfit(np.log(dts), np.log(errors), 1)
    # measured 1.65 (local orders 1.54 / 1.63 / 1.76 / 1.90 towards dt -> 0, against dt =
    # 0.003125: errors 1.32e-3, 4.53e-4, 1.47e-4, 4.33e-5 um on a growth of 0.23 um). It was 1.99
    # (1.12e-3, 2.82e-4, 7.24e-5, 2.05e-5) before etd2's carried self-field (steppers.py): that
    # takes the self-field of the last window with the rate it was built with, exact in the slaved
    # limit D dt/h^2 >> 1 (it removed a stage 2-cycle that froze the state 0.66 % short of the
    # equilibrium, tests/validation/test_dynamics.py) but an O(rho dt) change of the stage flux
    # where D dt/h^2 = 1.25-10 as here (rho = G_1/g = 0.5-0.9); O(dt^2) only once D dt/h^2 << 1.
    # Bound: > 1.5 still excludes first order (Lie: 1.24); < 2.2 as before.
    # With the far-field correction (the default since 2026-12-18; its rate is extrapolated to
    # each stage's time, validation/far_field.py): errors against dt = 0.0125 of 1.43e-3,
    # 4.89e-4, 1.57e-4, 4.50e-5 um, fit 1.66 (the same runs without it: 1.31e-3 ... 4.24e-5, 1.65).
    assert 1.5 < order < 2.2
    # at the same dt the first-order Lie splitting is less accurate: measured 1.12e-4 um against
    # etd2's 4.24e-5 (2.6x; 5.9x before the carried self-field, see above): bound 2x
    lie = np.abs(run_two_droplets(2.0, 0.1, 3.0, 10.0) - run_two_droplets(2.0, 0.0125, 3.0, 10.0))
    assert errors[-1] < lie.max() / 2


def test_fast_integrator_converges_in_grid_spacing():
    """R0 = 3 um: the kernel width is 1.5 R (> h) on every grid, so only the sampling changes.

    Without the overlap correction ('sphere_self'): the 7-point Laplacian is second order, but the kernel's sampled, cut (at 2 sigma, a window of
    ceil(2 sigma / h) cells) and folded weights change irregularly with h, so the observed order is
    about one: measured errors 5.8e-4, 4.4e-4, 1.4e-4 um for h = 4, 2, 1 against h = 0.5 (on a
    growth of 0.156 um: 0.4 %, 0.3 %, 0.09 %), fitted order 1.05. Fixed dt = 0.2 s on all grids,
    so the time error is common and cancels in the differences."""
    ref = run_two_droplets(0.5, 0.2, 3.0, 5.0, far_field_correction=False)
    hs = [4.0, 2.0, 1.0]
    errors = np.array(
        [
            np.abs(run_two_droplets(h, 0.2, 3.0, 5.0, far_field_correction=False) - ref).max()
            for h in hs
        ]
    )
    order = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    # With the overlap correction (coupling 'sphere', kernel-average read) the kernel drops out of
    # the pair's interaction, so the irregular sampling no longer shows: measured errors 7.6e-4,
    # 2.2e-4, 6.3e-5 um, pairwise orders 1.77 and 1.81, fit 1.79 -- the Laplacian's second order,
    # approached from below. (The self-only coupling 'sphere_self' gave order 1.02, pairwise 0.40
    # and 1.65.) 1.5-2.3 excludes first order and leaves the measured pairwise spread twice over.
    assert 1.5 < order < 2.3
    assert errors[0] < 0.01 * (ref - 3.0).min()  # < 1 % of the growth already at h = R * 4/3
    assert errors[-1] < errors[0] / 2


def test_far_field_correction_converges_in_grid_spacing():
    """The scene above with the default far-field correction. It moves the radii by 2.8e-3 um
    (2 % of the growth: the droplets start in a uniform supersaturated field, whose fast initial
    depletion has a large curvature at the kernels), and carries an h-dependence of a few % of
    itself: measured errors 7.2e-4, 1.7e-4, 1.1e-4 um for h = 4, 2, 1 against h = 0.5 (fitted
    order 1.36, not the Laplacian's 1.8). What is irregular in h is the kernel width's residual
    effect, not the correction: the widths snap to the ladder s_h 2^(k/16), a different rung on
    each grid, and with a ladder 2^(k/4096) (widths ~exact) the *kernel-average read* too gives
    order 0.97 here (errors 8.7e-4, 1.9e-4, 2.3e-4 um); in this fast transient the rate filter
    (validation/far_field.py) starts from 0 and lags by T = 3 m2/D ~ 1 s, so part of the width
    dependence stays. Asserted what holds with margin: the errors fall with h, the finest is
    below half the coarsest, and all are below 1 % of the growth (measured 0.6 %)."""
    ref = run_two_droplets(0.5, 0.2, 3.0, 5.0)
    errors = [np.abs(run_two_droplets(h, 0.2, 3.0, 5.0) - ref).max() for h in (4.0, 2.0, 1.0)]
    assert errors[0] > errors[1] > errors[2], errors
    assert errors[2] < errors[0] / 2, errors
    assert max(errors) < 0.01 * (ref - 3.0).min(), errors


def test_background_drift_takes_fewer_steps_and_is_more_accurate_on_the_fig3_scene():
    """etd2's f_t through c_sat AND the background (the default) against through c_sat alone,
    Fig. 3 scene, 100 um, h 5, seed 1 (4 cavitated), against tol 1e-3 (SolverConfig.
    equilibrium_drift; docs/validation_solver.md, "Fewer steps")."""
    from elastocav import get_preset
    from elastocav.validation import sample_droplets

    params = get_preset("fig3_breakage")
    box = Box(length=100.0, spacing=5.0)
    droplets = sample_droplets(params, box.length, rng=1)

    def run(**config):
        res = simulate_droplets(
            params,
            box,
            droplets,
            t_end=params.t_final,
            save_times=[params.t_final],
            config=SolverConfig(**config),
        )
        return res.final_radii, res.diagnostics["steps"]

    ref, _ = run(error_tolerance=1e-3)
    cav = ref > params.R_cav
    assert cav.sum() == 4
    out = {}
    for drift in ("c_sat", "background"):
        radii, steps = run(equilibrium_drift=drift)
        assert ((radii > params.R_cav) == cav).all()  # the same droplets cavitate
        out[drift] = (float(np.sqrt(np.mean((radii - ref)[cav] ** 2))), steps)
    # measured against tol 1e-4 (itself 4.6e-4 um from tol 1e-3): c_sat 576 steps, rms 6.6e-3 um;
    # background 457 steps, 2.5e-3 um. Bounds 0.9 and 0.6 of c_sat's: about halfway between the
    # measured ratios (0.79, 0.38) and 1; tol 1e-3's own error (4.6e-4 um) is 7 % of c_sat's
    (err_c, steps_c), (err_b, steps_b) = out["c_sat"], out["background"]
    assert steps_b < 0.9 * steps_c
    assert err_b < 0.6 * err_c
