"""SI figures in quick mode: R_cav dependence, polydispersity, double and triple quench."""

import json

import numpy as np


def test_si_cavitation_radius_quick(quick_figure):
    drawn = quick_figure("si_cavitation_radius")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 5_000
    meta = json.loads((tmp_path / "si_cavitation_radius.json").read_text())
    # the theory's absorbing radius is R_cav: n ~ R_cav^-0.56 (deterministic, docs)
    assert -0.7 < meta["slope_log_n_log_Rcav_theory"] < -0.4
    # the SI: simulated n "basically" independent of R_cav; we measure a slope of -0.2. Three seeds
    # of ~12 droplets per point give a slope error of about 0.25 over the factor 6 in R_cav, so
    # the claim holds if the slope is within that of zero and flatter than the theory's
    slope = meta["slope_log_n_log_Rcav_sim"]
    assert -0.5 < slope < 0.3 and slope > meta["slope_log_n_log_Rcav_theory"]


def test_si_polydispersity_quick(quick_figure):
    # drawn in the folder of fig4: reuses its cached 3D runs
    drawn = quick_figure("si_polydispersity")
    png, shared_out = drawn.png, drawn.out
    assert png.stat().st_size > 5_000
    meta = json.loads((shared_out / "si_polydispersity.json").read_text())
    pd = np.array(meta["A"]["polydispersity_mean"] + meta["B"]["polydispersity_mean"])
    # cavitated droplets are nearly monodisperse (Fig. 2 title): 5-11 % measured, < 25 % allowed
    assert np.all((pd > 0) & (pd < 0.25)), pd


def test_si_double_quench_quick(quick_figure):
    drawn = quick_figure("si_double_quench")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 10_000
    meta = json.loads((tmp_path / "si_double_quench.json").read_text())
    first, before, final = meta["cavitated_at_snapshots"]
    # nothing new cavitates between the first burst and the switch; the switch adds a generation
    assert before == meta["first_generation"] and final == before + meta["second_generation"]
    assert meta["second_generation"] >= 2 and 0 < first <= before


def test_si_triple_quench_quick(quick_figure):
    drawn = quick_figure("si_triple_quench")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 10_000
    meta = json.loads((tmp_path / "si_triple_quench.json").read_text())
    seg = meta["simulation_by_segment"]
    # three generations, each smaller than the one before (later start, same excess per volume)
    assert all(seg[k]["count"] >= 2 for k in "012")
    assert seg["0"]["R_mean"] > seg["1"]["R_mean"] > seg["2"]["R_mean"]
    # the reduced model finds three generations too, and the same ordering of final radii
    red = meta["reduced_generations"]
    assert red["segments"] == [0, 1, 2] and np.all(np.diff(red["final_radii"]) < 0)
