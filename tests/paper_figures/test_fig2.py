"""Fig. 2 in quick mode: NH droplets all grow, BR leaves most at mesh size; both follow the growth law."""

import json


def test_fig2_quick(quick_figure):
    drawn = quick_figure("fig2")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 20_000 and (tmp_path / "fig2.pdf").exists()
    meta = json.loads((tmp_path / "fig2.json").read_text())
    NH, BR = meta["NH"], meta["BR"]
    # Neo-Hookean: the ell_i range is tiny, every nucleated droplet passes 5E/6 and grows
    assert NH["cavitated"] == NH["nucleated"] > 0
    # Breakage: "a large number of microscopic droplets, which apparently do not grow"
    assert BR["cavitated"] >= 3 and BR["nucleated"] > 10 * BR["cavitated"]
    assert BR["R_max_small"] < 1.0  # held below R_cav by the mesh
    # the cavitated droplets absorb the excess material: at the simulated density the growth law
    # gives their mean radius at t_final; what has not yet diffused in is a few % (measured 0.5 %
    # BR, 3 % NH), so 8 % bounds it
    for model in (NH, BR):
        assert abs(model["R_mean_at_t_final"] / model["R_growth_law_at_t_final"] - 1) < 0.08
    # monodisperse large droplets (the title of the figure): std/mean below 15 %
    assert BR["R_std_at_t_final"] < 0.15 * BR["R_mean_at_t_final"]
    assert NH["conservation_error"] < 1e-8 and BR["conservation_error"] < 1e-8
