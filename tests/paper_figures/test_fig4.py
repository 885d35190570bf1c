"""Fig. 4 in quick mode: the simulated trends of n and the size of the theory's overestimate."""

import json

import numpy as np


def test_fig4_quick(quick_figure):
    drawn = quick_figure("fig4")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 10_000 and (tmp_path / "fig4.pdf").exists()
    meta = json.loads((tmp_path / "fig4.json").read_text())
    A, B = meta["A"], meta["B"]
    # the quick points span eta/m x100 and alpha x32, where the theory changes n by x8 and x6;
    # with about 2 x 8 cavitated droplets per point (Poisson error ~25 %) the simulated trend
    # must show with the same sign and at least half that size (x3)
    assert A["n_sim_mean"][0] > 3 * A["n_sim_mean"][-1]
    assert B["n_sim_mean"][-1] > 3 * B["n_sim_mean"][0]
    assert np.all(np.diff(A["n_theory"]) < 0) and np.all(np.diff(B["n_theory"]) > 0)
    # the paper: the theory overestimates n "by roughly a factor of 2"; we measure 1.2-2.5 per
    # point (median ~1.4); a ratio below 1 or above 4 would be a different result, not noise
    ratios = np.array(A["ratio_theory_over_sim"] + B["ratio_theory_over_sim"])
    assert np.all((ratios > 1.0) & (ratios < 4.0)), ratios
    # the dynamic reduced model lies below the theory everywhere (the absorber grows)
    assert np.all(np.array(A["n_dynamic"]) < np.array(A["n_theory"]))
    assert meta["A"]["conservation_error_max"] < 1e-6
