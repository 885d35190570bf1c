"""The mutation check of bench/mutations.py: every pattern still exists, and (slow) every mutant dies."""

import importlib.util
import sys
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[1] / "bench" / "mutations.py"
_spec = importlib.util.spec_from_file_location("bench_mutations", _PATH)
mutations = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = mutations  # dataclasses look their module up there
_spec.loader.exec_module(mutations)


@pytest.mark.parametrize("mutation", mutations.MUTATIONS, ids=lambda m: m.name)
def test_pattern_occurs_exactly_once(mutation, tmp_path):
    """A refactor that moves the code must move the mutation too, or the check measures nothing."""
    source = mutations.ROOT / mutation.path
    (tmp_path / mutation.path).parent.mkdir(parents=True)
    (tmp_path / mutation.path).write_text(source.read_text())
    mutations.apply(mutation, tmp_path)
    assert (tmp_path / mutation.path).read_text() != source.read_text()
    for test in mutation.tests:
        assert (mutations.ROOT / test.split("::")[0]).is_file(), test


@pytest.mark.slow
@pytest.mark.parametrize("mutation", mutations.MUTATIONS, ids=lambda m: m.name)
def test_mutant_is_killed(mutation):
    result = mutations.run_mutation(mutation)
    assert result["status"] == "killed", result
