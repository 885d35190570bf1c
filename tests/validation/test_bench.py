"""The 3D benchmark script runs (quick mode: 60 um, 20 s) and its py-pde row is the paper's model."""

import importlib.util
import json
from pathlib import Path

import pytest

from tests.extras import require

BENCH = Path(__file__).resolve().parents[2] / "bench" / "bench_validation.py"


def _module():
    spec = importlib.util.spec_from_file_location("bench_validation", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_bench_quick_mode_runs_every_row(tmp_path, capsys):
    require("pde")
    out = tmp_path / "rows.json"
    argv = ["--quick", "--pypde-backend", "scipy", "--json", str(out)]
    assert _module().main(argv) == 0
    rows = json.loads(out.read_text())
    methods = [r["method"] for r in rows["scene"]]
    assert methods[0] == "ours, default (etd2)" and "explicit Euler, sphere" in methods
    assert all(r["conservation_error"] < 1e-10 for r in rows["scene"] if "conservation_error" in r)
    pp = rows["scene"][-1]
    assert pp["coupling"] == "point" and pp["integrator"] == "explicit"
    # the same model and dt rule on the same grid: rounding only (measured 6e-15 um)
    assert pp["max_dR_vs_ours"] < 1e-10 and pp["ours_steps_to_same_t"] == pp["measured_steps"]
    assert [r["L_um"] for r in rows["scaling"]] == [40.0, 60.0]
    assert all(r["peak_rss_GiB"] > 0 for r in rows["scaling"])
    assert "| method |" in capsys.readouterr().out
