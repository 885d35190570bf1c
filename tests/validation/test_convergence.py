"""CI-sized convergence of the 3D solver (issue 10, item 1): each numerical knob changed on one
small scene, the observable must not move by more than the measured scatter allows; and etd2's
order in time on stiff droplets under a quench. The full table is bench/bench_convergence.py.

Scene: preset fig3_breakage, 60 um cube, sites of seed 8, the whole quench (853 s): two droplets
cavitate and grow to 6.30 / 7.92 um, so std R / <R> = 0.114 measures the competition between
them, the observable that the overlap correction (sphere_self: 0.085 at s_R 1.5, 0.036 at s_R 3)
and the far-field correction (kernel-average read: 0.1140 at s_R 1.2, 0.1116 at s_R 3) fixed.
"""

import math

import numpy as np
import pytest

from elastocav import CoolingProtocol, get_preset
from elastocav.validation import Box, Droplets, SolverConfig, sample_droplets, simulate_droplets

PARAMS = get_preset("fig3_breakage")


def polydispersity(h, **config):
    box = Box(length=60.0, spacing=h)
    droplets = sample_droplets(PARAMS, 60.0, rng=8)
    t_end = PARAMS.t_final
    res = simulate_droplets(
        PARAMS, box, droplets, t_end=t_end, save_times=[t_end], config=SolverConfig(**config)
    )
    big = res.final_radii[res.final_radii > PARAMS.R_cav]
    assert len(big) == 2  # the same two droplets cavitate at every setting (measured)
    return big.std() / big.mean(), big.mean()


@pytest.fixture(scope="module")
def reference():
    return polydispersity(4.0)


#: s_R 1.2 and 3 (the ends of issue 10's range) may differ by at most this much in std R / <R>.
#: Argument: the far-field correction removes the O(m2) term of the kernel average (coupling
#: docstring); what is left is O((m2/(6 xi^2))^2) of the Taylor expansion plus the rate filter's
#: lag (validation/far_field.py). Here xi = (4 pi n <R>)^(-1/2) = 35 um and m2/(6 xi^2) = 0.18 for
#: the larger droplet at s_R 3 (m2 = 3 sigma^2 v(2), sigma = 23.7 um): the residual should be
#: ~0.18 of the uncorrected drift (2.1 % here), 0.4 %; measured 0.38 %. The bound, half the
#: uncorrected drift, fails when the correction is off (2.1 %) and leaves the residual 2.6x room.
KERNEL_WIDTH_SPREAD = 0.01


def test_polydispersity_does_not_depend_on_the_kernel_width(reference):
    """s_R = 1.2 and 3 against the default 1.5 and each other. Measured (far-field correction,
    the default): 0.11463 / 0.11464 / 0.11507 (s_R 1.2 - 3: 0.38 %); with the kernel-average read
    (``far_field_correction=False``, the default before) 0.11400 / 0.11367 / 0.11157 (2.1 %), which
    fails this test: see test_kernel_average_read_drifts_with_the_kernel_width."""
    poly_ref, _ = reference
    polys = {1.5: poly_ref}
    for width in (1.2, 3.0):
        polys[width], _ = polydispersity(4.0, kernel_width_radii=width)
        assert abs(polys[width] / poly_ref - 1.0) < KERNEL_WIDTH_SPREAD, (width, polys)
    assert abs(polys[3.0] / polys[1.2] - 1.0) < KERNEL_WIDTH_SPREAD, polys


def test_kernel_average_read_drifts_with_the_kernel_width():
    """The test above can fail: without the far-field correction the same scene's std R / <R>
    drops by 2.1 % from s_R 1.2 to 3 (measured 0.11400 -> 0.11157; the wide kernel reads the
    quench's falling far field too low around the larger droplet). Asserted: beyond
    KERNEL_WIDTH_SPREAD, i.e. the bound above rejects the uncorrected coupling."""
    narrow, _ = polydispersity(4.0, far_field_correction=False, kernel_width_radii=1.2)
    wide, _ = polydispersity(4.0, far_field_correction=False, kernel_width_radii=3.0)
    assert wide / narrow - 1.0 < -KERNEL_WIDTH_SPREAD, (narrow, wide)


def test_polydispersity_without_overlap_correction_depends_on_the_kernel_width():
    """sphere_self (self-potential only) at s_R 1.5 vs 3 measured 0.0849 vs 0.0360 (-58 %);
    asserted: more than 30 % apart."""
    narrow, _ = polydispersity(4.0, coupling="sphere_self")
    wide, _ = polydispersity(4.0, coupling="sphere_self", kernel_width_radii=3.0)
    assert wide < 0.7 * narrow, (narrow, wide)


def test_grid_halving_keeps_the_observables(reference):
    """h = 6 -> 3 um (10^3 -> 20^3 cells). Measured over h = 6 / 5 / 4 / 3 / 2.5 um: std/<R> =
    0.11397 / 0.11530 / 0.11464 / 0.11467 / 0.11446 and <R> = 7.1121 / 7.1097 / 7.1106 /
    7.1106 / 7.1110 um (with the far-field correction; before it 0.11306 / 0.11431 / 0.11367 /
    0.11367 / 0.11346 and 7.1103 / 7.1081 / 7.1090 / 7.1090 / 7.1094): no systematic trend above
    a +-0.6 % scatter of std/<R> (the kernels' lattice sampling) and +-0.02 % of <R>. Bounds: 2 %
    and 0.1 % (about 3x the scatter; issue 10's target for the polydispersity is 3 %)."""
    coarse, mean_coarse = polydispersity(6.0)
    fine, mean_fine = polydispersity(3.0)
    assert abs(coarse / fine - 1.0) < 0.02, (coarse, fine)
    assert abs(mean_coarse / mean_fine - 1.0) < 1e-3, (mean_coarse, mean_fine)
    poly_ref, _ = reference
    assert abs(fine / poly_ref - 1.0) < 0.02, (fine, poly_ref)


def stiff_quench_radii(dt, drift="c_sat"):
    """Three intact droplets on the Breakage ramp (thresholds 2-3 MPa: none cavitates) follow
    their moving equilibrium under the Fig. 3 quench for 400 s; fixed steps dt (k dt up to 160:
    stiff), 32 um box, h = 4 um."""
    droplets = Droplets(
        positions=[[10.0, 12.0, 14.0], [22.0, 20.0, 18.0], [6.0, 25.0, 26.0]],
        thresholds=[3e6, 2e6, 2.5e6],
    )
    res = simulate_droplets(
        PARAMS,
        Box(length=32.0, spacing=4.0),
        droplets,
        t_end=400.0,
        save_times=[400.0],
        protocol=CoolingProtocol.from_parameters(PARAMS),
        initial_radii=0.3,
        config=SolverConfig(
            integrator="etd2",
            error_tolerance=10.0,
            dt_max=dt,
            dt_initial=dt,
            equilibrium_drift=drift,
        ),  # every step is dt
    )
    return res.final_radii


def test_etd2_is_second_order_on_stiff_droplets_under_a_quench():
    """The non-autonomous ROS2 terms (gamma dt df/dt through c_sat(t) alone:
    ``equilibrium_drift="c_sat"``, the default until 2026-12-22) keep etd2 second order
    where k dt >> 1. Measured errors against dt = 1.25 s at dt = 40 / 20 / 10 s: 2.1e-3 / 1.8e-4 /
    3.6e-5 um (fitted order 2.9: pre-asymptotic, the ramp's c_eq is exponential in R); without
    the terms (and with the old flux cap) 4.3e-2 / 2.0e-2 / 8.9e-3 (order 1.1); without them and
    uncapped the 40 s run cavitates spuriously (2.7 um). Bounds: order > 1.6 and error(10 s) <
    3e-4 um (8x the measured; first order gives ~1e-2)."""
    ref = stiff_quench_radii(1.25)
    assert np.all((ref > 0.4) & (ref < 0.7))  # intact, on the ramp (0.47 / 0.65 / 0.54 um)
    dts = [40.0, 20.0, 10.0]
    errors = [np.abs(stiff_quench_radii(dt) - ref).max() for dt in dts]
    order = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert order > 1.6, (order, errors)
    assert errors[-1] < 3e-4, errors
    assert math.isfinite(order)


def test_background_drift_is_second_order_on_stiff_droplets_at_the_default_steps():
    """The default f_t (through c_sat and the background's filtered rate) on the scene above,
    against dt = 0.3125 s. Measured errors at dt = 40 / 20 / 10 / 5 / 2.5 s: 5.2e-4 / 6.4e-4 /
    2.1e-4 / 5.0e-5 / 6.2e-6 um, fitted order 2.55 over 10-2.5 s (the test above's fit over
    40-10 s would be 0.65: at steps >> the default dt_max 2 s the background term is the less
    accurate one, c_sat's errors being 2.1e-3 / 1.6e-4 / 2.1e-5 / 4.6e-5 / 2.7e-5 um against its
    own dt = 0.3125 s run). Bounds: order > 1.6 over 10-2.5 s, and at 2.5 s below half of
    c_sat's error (measured 0.23x)."""
    ref = stiff_quench_radii(0.3125, "background")
    assert np.all((ref > 0.4) & (ref < 0.7))  # intact, on the ramp
    dts = [10.0, 5.0, 2.5]
    errors = [np.abs(stiff_quench_radii(dt, "background") - ref).max() for dt in dts]
    order = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert order > 1.6, (order, errors)
    c_sat = np.abs(stiff_quench_radii(2.5) - stiff_quench_radii(0.3125)).max()
    assert errors[-1] < 0.5 * c_sat, (errors, c_sat)
