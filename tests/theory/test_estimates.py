"""The SI's estimates, to the digits the SI prints."""

import pytest

from elastocav import Parameters
from elastocav.theory.estimates import (
    capillary_length,
    nucleation_barrier,
    nucleation_driving_strength,
    nucleation_radius,
    nucleation_suppression,
    ostwald_rate,
    ostwald_time,
    thermal_energy,
)


def _printed(value, digits):
    return float(f"{value:.{digits}g}")


def test_nucleation_numbers():
    p = Parameters()
    g = nucleation_driving_strength(p.c0, p.delta_c, p.c_in_kT)
    # circular: C0_PAPER is derived from R_nuc = 3.09 nm (elastocav/parameters.py), so this checks
    # only the round trip. The independent checks are the barrier and kT below (the SI's other
    # printed numbers) and c0 - delta_c = 0.054 (tests/test_parameters.py)
    assert _printed(nucleation_radius(g) * 1e3, 3) == 3.09  # nm
    assert _printed(nucleation_barrier(g), 3) == 1.76e-19  # J
    # the SI prints 42.4 kT; at T = 300 K the same barrier is 42.49 kT (docs/paper_discrepancies.md)
    assert nucleation_barrier(g) / thermal_energy(300.0) == pytest.approx(42.49, abs=0.005)
    assert 1e-20 < nucleation_suppression(g) < 1e-18  # "suppressed by 1e-19"


def test_ostwald_numbers():
    assert _printed(capillary_length() * 1e3, 1) == 0.8  # nm
    # We assert 2.16e-6 1/s, the SI's formula on the SI's printed inputs, by hand:
    # D l_gamma c_eq/(c_in R^3) = 50 * 8e-4 * 0.054 / 10^3 = 2.160e-6. The SI prints 2.14e-6, 0.9 %
    # lower, which no rounding of those inputs explains (c_eq = c0 - delta_c = 0.0538 gives 2.15e-6);
    # the SI's number is a recorded discrepancy (docs/paper_discrepancies.md), not a target.
    assert ostwald_rate() == pytest.approx(50 * 8e-4 * 0.054 / 1e3, rel=1e-12)
    assert _printed(ostwald_rate(), 3) == 2.16e-6
    assert abs(ostwald_rate() / 2.14e-6 - 1) > 0.005  # the discrepancy is real, not rounding
    assert round(ostwald_time() / 3600, -1) == 130  # "about 130 h"


def test_bad_input():
    with pytest.raises(ValueError, match="delta_c"):
        nucleation_driving_strength(0.05, 0.06, 11e6)
