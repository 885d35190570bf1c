"""Growth of several generations that share the excess material: closed forms, balance, errors."""

import math

import numpy as np
import pytest

from elastocav.protocols import CoolingProtocol
from elastocav.reduced.growth import SharingRule, compute_generation_volumes

V_CAV = 4.0 * math.pi / 3.0  # R_cav = 1 um


def test_sharing_rules_in_closed_form():
    protocol = CoolingProtocol.linear(c0=0.07, alpha=1e-5, delta_c=0.016)
    n, t = np.array([2e-6, 1e-6]), np.array([100.0, 800.0])
    c1 = protocol.c_sat(t[0])
    before = c1 - protocol.c_sat(t[1])  # material taken up by generation 1 alone
    total = c1 - protocol.c_sat(protocol.t_final)
    V_vol, err_vol = compute_generation_volumes(
        n,
        t,
        protocol.c_sat,
        protocol.t_final,
        c_in=1.0,
        R_cav=1.0,
        rule=SharingRule.EQUAL_VOLUME_RATE,
    )
    V_dif, err_dif = compute_generation_volumes(
        n, t, protocol.c_sat, protocol.t_final, c_in=1.0, R_cav=1.0
    )
    # both close the balance to round-off (a few terms, one brentq at 1e-15)
    for V, err in ((V_vol, err_vol), (V_dif, err_dif)):
        assert err < 1e-13
        assert np.sum(n * (V - V_CAV)) == pytest.approx(total, rel=1e-13)
    # equal volume rates: generation 1's head start stays a constant volume difference
    assert V_vol[0] - V_vol[1] == pytest.approx(before / n[0], rel=1e-12)
    # diffusion-limited: a constant difference in R^2, fixed when generation 2 appears
    R2 = (V_dif / V_CAV) ** (2.0 / 3.0)
    R1_at_t2_sq = ((V_CAV + before / n[0]) / V_CAV) ** (2.0 / 3.0)
    assert R2[0] - R2[1] == pytest.approx(R1_at_t2_sq - 1.0, rel=1e-10)  # cube roots: ~1e-15 each
    # uptake proportional to R favours the larger, older droplets
    assert V_dif[0] - V_dif[1] > V_vol[0] - V_vol[1]


def test_empty_input_and_bad_onsets():
    protocol = CoolingProtocol.linear(c0=0.07, alpha=1e-5, delta_c=0.016)
    V, err = compute_generation_volumes([], [], protocol.c_sat, 100.0, c_in=1.0, R_cav=1.0)
    assert V.size == 0 and math.isnan(err)
    with pytest.raises(ValueError, match="onset_times"):
        compute_generation_volumes(
            [1e-6, 1e-6], [200.0, 100.0], protocol.c_sat, 1000.0, c_in=1.0, R_cav=1.0
        )
