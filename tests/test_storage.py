"""Atomic writers: complete file or none, parameters round-trip through HDF5."""

import ast
from pathlib import Path

import h5py
import matplotlib.pyplot as plt
import pytest

from elastocav import get_preset
from elastocav.storage import (
    read_parameters,
    savefig_atomic,
    write_hdf5_atomic,
    write_parameters,
    write_text_atomic,
)


def test_failed_write_leaves_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "a.txt"
    write_text_atomic(path, "old")

    def broken(h5):
        h5.attrs["x"] = 1
        raise KeyboardInterrupt  # an interrupt in the middle of a write

    with pytest.raises(KeyboardInterrupt):
        write_hdf5_atomic(tmp_path / "b.h5", broken)
    assert not (tmp_path / "b.h5").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
    assert path.read_text() == "old"


def test_parameters_round_trip(tmp_path):
    params = get_preset("si_triple_quench")
    write_hdf5_atomic(tmp_path / "p.h5", lambda h5: write_parameters(h5, params))
    with h5py.File(tmp_path / "p.h5") as h5:
        assert read_parameters(h5) == params
        assert h5["parameters"].attrs["alpha"] == params.alpha


def test_savefig_atomic(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1])
    assert savefig_atomic(fig, tmp_path / "f.pdf").stat().st_size > 1000
    plt.close(fig)


def test_written_files_get_the_usual_permissions(tmp_path):
    import os

    path = write_text_atomic(tmp_path / "p.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_json_is_written_only_through_the_storage_helpers():
    """No module calls json.dump/json.dumps itself (they write NaN/Infinity): every JSON writer and
    --json printer goes through elastocav.storage.dumps_json / write_json_atomic (issue 9.6)."""
    root = Path(__file__).resolve().parents[1]
    offenders = []
    for folder in ("elastocav", "theory", "reduced", "validation", "paper_figures", "bench"):
        for path in sorted((root / folder).rglob("*.py")):
            if path == root / "elastocav" / "storage.py":
                continue
            for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
                if (
                    isinstance(node, ast.Call)
                    and isinstance(node.func, ast.Attribute)
                    and node.func.attr in ("dump", "dumps")
                    and isinstance(node.func.value, ast.Name)
                    and node.func.value.id == "json"
                ):
                    offenders.append(f"{path.relative_to(root)}:{node.lineno}")
    assert not offenders, f"use elastocav.storage.dumps_json / write_json_atomic in {offenders}"
