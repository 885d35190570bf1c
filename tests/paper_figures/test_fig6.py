"""Fig. 6 in quick mode: n falls with E when pressures scale with E; the inverse problem's m(E)
reproduces the target and rises with E; an experiment CSV replaces the illustrative target."""

import json
import math

import numpy as np

from elastocav import get_preset
from elastocav.paper_figures import fig6
from elastocav.theory import solve_density


def test_fig6_quick(quick_figure):
    drawn = quick_figure("fig6")
    png, tmp_path = drawn.png, drawn.out
    assert png.stat().st_size > 10_000 and (tmp_path / "fig6.pdf").exists()
    meta = json.loads((tmp_path / "fig6.json").read_text())
    assert meta["target"].startswith("illustrative")
    # scaling the pressures with E lowers n (theory: x2.9 from 60 to 500 kPa); the simulations
    # must show at least x2 (two seeds, ~10 droplets per point: ~25 % error per point)
    th, sim = meta["n_theory_at_E_sim"], meta["n_sim_mean"]
    assert th[0] > 2.5 * th[-1] and sim[0] > 2 * sim[-1]
    m = np.array(meta["m_inverse_per_um3"], dtype=float)  # null (unreachable) -> NaN
    ok = np.isfinite(m)
    assert ok.sum() >= 8 and np.all(np.diff(m[ok]) > 0)  # stiffer needs more nucleation sites
    # the root reproduces the target: brentq's tolerance is 1e-10 in log m, the theory's own
    # root tolerance far below 1e-6
    E = meta["E_inverse_Pa"][5]
    p = get_preset("fig6_breakage").with_stiffness(E)
    p = p.replace(m=m[5], eta_over_m=p.eta / m[5])
    assert math.isclose(solve_density(p), meta["n_target_at_E_inverse"][5], rel_tol=1e-6)


def test_fig6_experiment_csv(quick_figure, tmp_path):
    # the 3D runs are those of the quick fig6 (its sweep cache, linked); only the target changes
    shared = quick_figure("fig6").out
    (tmp_path / "cache").symlink_to(shared / "cache", target_is_directory=True)
    csv = tmp_path / "style.csv"
    csv.write_text("E_Pa,n_per_um3\n100000,1e-5\n200000,2e-5\n300000,3e-5\n")
    fig6.main(quick=True, out=tmp_path, experiment=csv)
    meta = json.loads((tmp_path / "fig6.json").read_text())
    assert "fitted" in meta["target"]
    # the fitted line is n = 1e-10 E exactly
    assert np.allclose(meta["n_target_at_E_inverse"], 1e-10 * np.array(meta["E_inverse_Pa"]))
