"""The fast integrator converges at first order in its step-size control (Lie splitting)."""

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
            config=SolverConfig(growth_tolerance=tol, dt_max=10.0, dt_initial=1e-3),
        )
        final[tol] = res.final_radii
    tols = [0.04, 0.02, 0.01, 0.005]
    errors = [np.abs(final[t] - final[0.00125]).max() for t in tols]
    order = np.polyfit(np.log(tols), np.log(errors), 1)[0]
    # Lie splitting with a step proportional to the tolerance is first order: measured 0.84
    # (the reference at tol/4 of the finest still carries ~ 1/4 of its error, lowering the fit)
    assert 0.6 < order < 1.4
    assert errors[2] < 0.005 * final[0.00125].max()  # default tolerance: < 0.5 % in R (0.13 %)
