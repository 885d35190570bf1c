"""SI pressure-curve figure in quick mode: files, and the curve is the Breakage law."""

import numpy as np

from elastocav import Parameters


def test_quick(quick_figure):
    drawn = quick_figure("si_pressure_curve")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 5_000
    R, low, high = np.loadtxt(
        tmp_path / "si_pressure_curve.csv", delimiter=",", skiprows=1, unpack=True
    )
    p = Parameters()
    # quick grid spacing 0.01 um on a ramp of length 0.9 um: the largest sampled value is within
    # 1.2 % below the peak P_cav_min
    assert 0.98 * p.P_cav_min < low.max() <= p.P_cav_min
    assert np.all(high >= low) and np.allclose(low[R > p.R_cav], p.P_inf)
