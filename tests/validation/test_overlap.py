"""The overlap pair search (validation/overlap.py) against brute force over every image."""

import numpy as np
import pytest
import scipy.spatial

from elastocav.validation.grid import Box
from elastocav.validation.overlap import PairTable, find_pairs


def _brute_force(x, reach, targets, box):
    """Every (target i, source j, image op) by direct distances: all 27 image operations.

    Walls: op digit 1/2 per axis mirrors at the low/high wall (x -> -x, x -> 2L - x), the source
    may be the target itself. Periodic: only the nearest copy counts (minimum over the 27 shifts).
    """
    L = box.length
    d = np.stack(np.unravel_index(np.arange(27), (3, 3, 3), order="F"), axis=1)  # op digits
    found = set()
    for i in targets:
        for j in range(len(x)):
            if box.periodic:
                if j == i:
                    continue
                images = x[j] + np.where(d == 1, -L, np.where(d == 2, L, 0.0))
                op = int(np.argmin(np.linalg.norm(x[i] - images, axis=1)))
                ops = [op]
            else:
                images = np.where(d == 1, -x[j], np.where(d == 2, 2 * L - x[j], x[j]))
                ops = [op for op in range(27) if op or j != i]
            for op in ops:
                if np.linalg.norm(x[i] - images[op]) < reach[i] + reach[j]:
                    found.add((int(i), j, op))
    return found


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("seed", [0, 1])
def test_pair_search_equals_brute_force(periodic, seed):
    # 80 droplets in a 40 um box with reaches 2-9 um (narrow and wide kernels): many pairs, and
    # many wall images / periodic copies (a quarter of the points lie within 9 um of a wall)
    rng = np.random.default_rng(seed)
    box = Box(length=40.0, spacing=2.0, periodic=periodic)
    x = rng.random((80, 3)) * box.length
    reach = np.where(rng.random(80) < 0.3, rng.uniform(5, 9, 80), 2.0 * box.spacing)
    targets = np.sort(rng.choice(80, size=50, replace=False))
    tree = scipy.spatial.cKDTree(x, boxsize=box.length if periodic else None)
    i, j, op = find_pairs(tree, x, reach, targets, box)
    got = set(zip(i.tolist(), j.tolist(), op.tolist(), strict=True))
    assert len(got) == len(i)  # no pair twice
    expected = _brute_force(x, reach, targets, box)
    assert len(expected) > 100
    assert got == expected


@pytest.mark.parametrize("periodic", [False, True])
def test_incremental_pair_list_equals_a_fresh_search(periodic):
    # PairTable.pairs re-searches only the droplets whose width changed since the last call;
    # along a sequence of widenings (and one narrowing back) every list must be, bit for bit,
    # the one a fresh table finds for the same widths (pairs, order, distances)
    rng = np.random.default_rng(4)
    box = Box(length=40.0, spacing=2.0, periodic=periodic)
    x = rng.random((80, 3)) * box.length
    table = PairTable(x, box, cutoff=2.0, narrow_width=1.0)
    s = np.ones(80)
    for step in range(8):
        grow = rng.choice(80, size=6, replace=False)
        s[grow] *= rng.uniform(1.1, 2.0, 6)
        if step == 5:
            s[grow[:2]] = 1.0  # two droplets narrow back: the full search
        got = table.pairs(s)
        fresh = PairTable(x, box, cutoff=2.0, narrow_width=1.0)
        want = fresh.pairs(s)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(table._dist, fresh._dist)
        assert len(got[0]) > 100
