"""The example in the package docstring runs as written."""

import re

import elastocav.reduced


def test_package_example_runs(tmp_path, monkeypatch, capsys):
    doc = elastocav.reduced.__doc__
    block = doc.split("::\n", 1)[1]
    code = "\n".join(line[4:] for line in block.splitlines() if line.startswith("    ") or not line)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "elastocav.reduced example", "exec"), {})
    out = capsys.readouterr().out
    # "n = 3.85e-06" is this example's own output (density_dynamic_details(fig3_breakage) at the
    # default 24 cells, rtol 1e-3: 3.8542e-6, printed error estimate 0.8 %). Independent check, a
    # finer grid: solve_density_dynamic(get_preset("fig3_breakage"), n_cells=48, rtol=1e-4) =
    # 3.8432e-6 (0.28 % lower, measured), which must lie within the printed error estimate.
    assert "n = 3.85e-06" in out
    match = re.search(r"n = (\S+) 1/um\^3 \(\+-(\S+)%\)", out)
    n, error = float(match.group(1)), float(match.group(2)) / 100
    assert abs(n / FINE_GRID_N - 1) < error
    assert (tmp_path / "cell.h5").exists()


#: fig3_breakage dynamic density at 48 cells, rtol 1e-4 (command in the test above).
FINE_GRID_N = 3.8432e-6
