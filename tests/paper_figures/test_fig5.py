"""Fig. 5 in quick mode: the rate increase creates a second, smaller generation (bidisperse)."""

import json


def test_fig5_quick(quick_figure):
    drawn = quick_figure("fig5")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 10_000 and (tmp_path / "fig5.pdf").exists()
    meta = json.loads((tmp_path / "fig5.json").read_text())
    first, second = meta["simulation_by_segment"]["0"], meta["simulation_by_segment"]["1"]
    # two generations, each with several droplets (quick run: 17 and 13 in a 150 um box)
    assert first["count"] >= 5 and second["count"] >= 3
    # bidisperse: the two peaks are separated by more than their widths (measured 3.4 um vs
    # 0.95 + 0.27 um)
    assert first["R_mean"] - second["R_mean"] > 1.5 * (first["R_std"] + second["R_std"])
    red = meta["reduced_generations"]
    assert red["segments"] == [0, 1] and red["final_radii"][0] > red["final_radii"][1]
    # the first generation forms under a single rate, where the dynamic cell model matched the 3D
    # density within ~30 % in Fig. 4; allow a factor 1.6 for 17 droplets (Poisson 25 %)
    assert 1 / 1.6 < first["density"] / red["densities"][0] < 1.6
