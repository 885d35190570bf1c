"""The example in the package docstring runs as written."""

import elastocav.reduced


def test_package_example_runs(tmp_path, monkeypatch, capsys):
    doc = elastocav.reduced.__doc__
    block = doc.split("::\n", 1)[1]
    code = "\n".join(line[4:] for line in block.splitlines() if line.startswith("    ") or not line)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "elastocav.reduced example", "exec"), {})
    assert "n = 3.85e-06" in capsys.readouterr().out
    assert (tmp_path / "cell.h5").exists()
