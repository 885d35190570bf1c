"""Fig. 3 in quick mode: R(alpha) falls for Breakage and stays for Neo-Hookean; R matches the
growth law at the simulated density; radii correlate with Voronoi cells."""

import json

import numpy as np


def test_fig3_quick(quick_figure):
    drawn = quick_figure("fig3")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 10_000 and (tmp_path / "fig3.pdf").exists()
    meta = json.loads((tmp_path / "fig3.json").read_text())
    NH, BR = meta["NH"], meta["BR"]
    # Breakage: alpha x16 raises the theory's n about x4, so R falls by 4^(1/3) = 1.6; the simulated
    # fall must be at least 1.3 (quick ensembles: ~10 droplets per point, ~10 % error on R)
    assert BR["R_sim_mean"][0] > 1.3 * BR["R_sim_mean"][-1]
    assert BR["R_theory"][0] > 1.3 * BR["R_theory"][-1]
    # Neo-Hookean: n = m is set by nucleation, the same seeds give the same droplets at every alpha,
    # so R may only drift by the diffusive lag at the fastest rate (measured 7 %): within 20 %
    ratio = NH["R_sim_mean"][0] / NH["R_sim_mean"][-1]
    assert 0.9 < ratio < 1.2, ratio
    # material balance: at its own density a cavitated droplet holds the growth law's volume, less
    # what has not diffused in by t_final (<10 % in R at the slowest rate)
    for model in (NH, BR):
        assert abs(model["R_sim_mean"][0] / model["R_growth_law_at_sim_density"][0] - 1) < 0.1
    # the paper's inset: R is strongly correlated with the Voronoi radius
    assert BR["voronoi_correlation"] > 0.3
    g = np.array(BR["pair_correlation"][next(iter(BR["pair_correlation"]))]["g"])
    assert np.all(np.isfinite(g))
