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
    # the paper: the theory overestimates n "by roughly a factor of 2". Pooled over the six points
    # (expected theory count sum n_theory V per seed, over the simulated count) we measure 1.76 with
    # 56 cavitated droplets, whose Poisson error is 1/sqrt(56) = 13 %: the paper's 2 within 3 sigma
    # is 1.2-2.8. Per point (6-14 droplets, 27-41 % Poisson error each) we measure 1.25-2.51; 3
    # sigma there spans more than 1-4, so per point we keep only the paper's ordering (> 1) and
    # twice its factor (< 4); the pooled ratio is the quantitative test.
    ratios = np.array(A["ratio_theory_over_sim"] + B["ratio_theory_over_sim"])
    assert np.all((ratios > 1.0) & (ratios < 4.0)), ratios
    expected = simulated = 0.0
    for panel in (A, B):
        for n_th, box, counts in zip(
            panel["n_theory"], panel["boxes_um"], panel["counts_per_seed"], strict=True
        ):
            expected += n_th * box**3 * len(counts)
            simulated += sum(counts)
    pooled = expected / simulated
    assert 2 * (1 - 3 / np.sqrt(simulated)) < pooled < 2 * (1 + 3 / np.sqrt(simulated)), pooled
    # the dynamic reduced model lies below the theory everywhere (the absorber grows)
    assert np.all(np.array(A["n_dynamic"]) < np.array(A["n_theory"]))
    assert meta["A"]["conservation_error_max"] < 1e-6
