"""The overlap pair search (validation/overlap.py) against brute force over every image."""

import numpy as np
import pytest
import scipy.spatial

from elastocav.validation.grid import Box
from elastocav.validation.overlap import find_pairs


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
