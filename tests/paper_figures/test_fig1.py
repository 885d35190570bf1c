"""Fig. 1 in quick mode: files written, and the barriers it shows are where the theory says."""

import json

import numpy as np


def test_fig1_quick(quick_figure):
    drawn = quick_figure("fig1")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 10_000 and (tmp_path / "fig1.pdf").exists()
    meta = json.loads((tmp_path / "fig1.json").read_text())
    # Breakage with P_inf < g < P_cav: a held state and a finite barrier; Neo-Hookean below 5E/6:
    # held forever (infinite barrier: null, as standard JSON has no Infinity)
    assert 0 < meta["cavitation_barrier_Breakage_Pa_um3"] < float("inf")
    assert meta["cavitation_barrier_Neo-Hookean_Pa_um3"] is None
    assert meta["units"]["cavitation_barrier_Neo-Hookean_Pa_um3"] == "Pa um^3"
    stable = [s for s in meta["stationary_Breakage_um"] if s[1]]
    assert len(stable) == 1 and 0.1 < stable[0][0] < 1.0
    data = np.loadtxt(tmp_path / "fig1.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(data))
