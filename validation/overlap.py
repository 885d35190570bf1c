r"""Overlap correction of the sphere coupling: pairs of kernels and wall images.

A droplet's kernel read contains, besides its own self-field (subtracted with the self-potential
g), the fields of every other sink in the box. Where two kernels do not overlap, the lattice field
of one kernel read by the other is the point-point field :math:`q/(4\pi D r)` of the
sharp-interface model (up to multipole and lattice corrections that decay like
:math:`(\sigma/r)^2` and :math:`(h/r)^2`). Where they overlap, it is smaller: the lattice pair
potential :math:`G_h(i, j) = g_{ij}/(D h)` of the two smoothed sinks. This module finds those pairs
and their potentials; :mod:`elastocav.validation.coupling` solves the fluxes with them.

Sources of a pair (i, j) are droplet j or one of its images: at a no-flux wall the field is the
free-lattice field of the kernel plus its mirror images (half-sample reflections, exactly the
folding of :func:`~elastocav.validation.kernels.fold_indices`), so droplet i sees the mirror images
of its neighbours and of itself (j = i). In a periodic box the source is the nearest periodic
copy. A pair enters where the kernel windows overlap: :math:`|x_i - x_j'| < (K_i + K_j) h` with
K the window half-width in cells; beyond, the truncated Gaussians' pair potential differs from
the point one by less than erfc(2) = 0.5 %.

Per pair and axis the kernels enter only through their folded cross-correlation
(:func:`~elastocav.validation.kernels.cross_correlation`); the pair potential is then the same
heat-kernel integral as the self-potential, steady or as the history sum of exact diffusion steps.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import scipy.spatial

from elastocav.validation import kernels
from elastocav.validation.grid import Box

__all__ = ["PairTable", "find_pairs"]

_PAIR_POINTS = 120  # quadrature nodes of pair potentials: 1e-5 relative (kernels docstring)
_N_OPS = 27  # image operation per axis: 0 identity, 1 and 2 (low/high mirror or -/+ period)


if kernels.numba is not None:

    @kernels.numba.njit(cache=True, nogil=True)
    def _merge_positions(a, v):  # pragma: no cover - compiled
        # np.searchsorted(a, v) for a sorted v too: one merge pass, O(len(a) + len(v))
        out = np.empty(len(v), np.int64)
        k = 0
        for m in range(len(v)):
            while k < len(a) and a[k] < v[m]:
                k += 1
            out[m] = k
        return out

else:

    def _merge_positions(a, v):
        return np.searchsorted(a, v)


def _op_digits(op: np.ndarray) -> np.ndarray:
    """(P,) op codes -> (P, 3) per-axis digits."""
    return np.stack([op % 3, (op // 3) % 3, op // 9], axis=1)


def _image_positions(x: np.ndarray, op: np.ndarray, box: Box) -> np.ndarray:
    """Positions (P, 3) of the images ``op`` of points x (P, 3)."""
    d, L = _op_digits(op), box.length
    if box.periodic:
        return x + np.where(d == 1, -L, np.where(d == 2, L, 0.0))
    return np.where(d == 1, -x, np.where(d == 2, 2.0 * L - x, x))


def _transpose_ops(op: np.ndarray, periodic: bool) -> np.ndarray:
    """Op of the pair (j, i) given the op of (i, j): mirrors are involutions, shifts change sign."""
    if not periodic:
        return op
    d = _op_digits(op)
    d = np.where(d == 0, 0, 3 - d)
    return d[:, 0] + 3 * d[:, 1] + 9 * d[:, 2]


def _ball(tree: scipy.spatial.cKDTree, y: np.ndarray, r: np.ndarray):
    """``(rows, js)``: all points js of ``tree`` within r[k] of y[k], flattened (no per-row loop)."""
    lists = tree.query_ball_point(y, r)
    lengths = np.fromiter(map(len, lists), np.int64, len(lists))
    js = np.fromiter(itertools.chain.from_iterable(lists), np.int64, int(lengths.sum()))
    return np.repeat(np.arange(len(lists)), lengths), js


def find_pairs(
    tree: scipy.spatial.cKDTree,
    x: np.ndarray,
    reach: np.ndarray,
    targets: np.ndarray,
    box: Box,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sources (droplets or images) whose kernel window overlaps a target's.

    Args:
        tree: cKDTree of all positions ``x`` (with ``boxsize`` for a periodic box).
        x: (N, 3) positions in um.
        reach: (N,) window half-widths K h in um.
        targets: indices of the droplets whose overlaps are wanted.
        box: the grid.

    Returns:
        ``(i, j, op)``: target, source droplet and the image op of the source (0: the droplet
        itself; never i = j with op 0). Overlap: ``|x_i - op(x_j)| < reach_i + reach_j``. One
        ball query for all targets (and their wall images), then array operations only.
    """
    targets = np.asarray(targets, dtype=np.int64)
    if len(targets) == 0:
        return (np.zeros(0, np.int64),) * 3
    r_max = float(reach.max())
    L = box.length
    if box.periodic:
        rows, js = _ball(tree, np.mod(x[targets], L), reach[targets] + r_max)
        i = targets[rows]
        other = js != i
        i, js = i[other], js[other]
        shift = np.round((x[i] - x[js]) / L).astype(np.int64)  # nearest periodic copy
        digits = np.where(shift == -1, 1, np.where(shift == 1, 2, 0))
        op = digits[:, 0] + 3 * digits[:, 1] + 9 * digits[:, 2]
        dist = np.linalg.norm(x[i] - _image_positions(x[js], op, box), axis=1)
    else:
        # per axis: which mirror images of each target lie within reach of the box
        xt = x[targets]
        rt = reach[targets] + r_max
        near = np.stack([np.ones_like(xt, bool), xt < rt[:, None], L - xt < rt[:, None]])
        d = _op_digits(np.arange(_N_OPS))  # (27, 3)
        ok = near[d[:, 0], :, 0] & near[d[:, 1], :, 1] & near[d[:, 2], :, 2]  # (27, T)
        ops, k = np.nonzero(ok)
        sel = targets[k]
        y = _image_positions(x[sel], ops, box)  # |op(x_i) - x_j| = |x_i - op(x_j)|
        rows, js = _ball(tree, y, rt[k])
        i, op = sel[rows], ops[rows]
        other = (op != 0) | (js != i)
        rows, i, js, op = rows[other], i[other], js[other], op[other]
        dist = np.linalg.norm(y[rows] - x[js], axis=1)
    keep = dist < reach[i] + reach[js]
    return i[keep], js[keep], op[keep]


def _windows(p: np.ndarray, s: np.ndarray, K: np.ndarray, width: int):
    """Unfolded first cells (P, 3) and zero-padded 1D Gaussian weights (P, 3, width)."""
    j0 = np.empty((len(p), 3), np.int64)
    w = np.zeros((len(p), 3, width))
    for k in np.unique(K):
        sel = np.flatnonzero(K == k)
        for axis in range(3):
            j, wk = kernels.compute_gaussian_weights(p[sel, axis], s[sel], int(k))
            j0[sel, axis] = j[:, 0]
            w[sel, axis, : 2 * k] = wk
    return j0, w


def _image_windows(j0, w, K, op, n, periodic):
    """Windows of the images ``op`` of kernels (j0, w): reversed weights at mirrored cells."""
    d = _op_digits(op)
    j0, w = j0.copy(), w.copy()
    for axis in range(3):
        for digit in (1, 2):
            sel = d[:, axis] == digit
            if not sel.any():
                continue
            if periodic:
                j0[sel, axis] += n if digit == 2 else -n
                continue
            width = 2 * K[sel]
            # cell j -> -1 - j (low wall) or 2n - 1 - j (high wall); the window runs backwards
            base = -1 if digit == 1 else 2 * n - 1
            j0[sel, axis] = base - (j0[sel, axis] + width - 1)
            ws = w[sel, axis]
            rev = np.zeros_like(ws)
            for k in np.unique(width):
                rows = np.flatnonzero(width == k)
                rev[rows, :k] = ws[rows, :k][:, ::-1]
            w[sel, axis] = rev
    return j0, w


class PairTable:
    """Lattice pair potentials g_ij = h G_h(i, op j) of overlapping kernels, cached by width.

    Args:
        positions: (N, 3) droplet centres in um.
        box: the grid.
        cutoff: kernel cut at cutoff * width (as in the coupling).
        narrow_width: the smallest kernel width in cells (s_h of the coupling).
    """

    def __init__(self, positions: np.ndarray, box: Box, cutoff: float, narrow_width: float):
        self.box, self.cutoff = box, cutoff
        self.x = np.asarray(positions, dtype=float)
        self.p = self.x / box.spacing - 0.5
        self.N = len(self.x)
        self.tree = scipy.spatial.cKDTree(
            np.mod(self.x, box.length) if box.periodic else self.x,
            boxsize=box.length if box.periodic else None,
        )
        self._keys = np.zeros(0, np.int64)  # sorted (i N + j) 27 + op of the cached pairs
        self._si = self._sj = self._g = np.zeros(0)
        self._hist: dict[float, np.ndarray] = {}
        self._last_s: np.ndarray | None = None
        self._last: tuple | None = None
        self._static: tuple | None = None
        self._g_of: tuple | None = None  # the pair list that _g belongs to
        self._last_keys = np.zeros(0, np.int64)
        self._dist = np.zeros(0)  # centre distances |x_i - op(x_j)| of the last pair list
        self._s_narrow = float(narrow_width)
        self._extra: tuple | None = None  # pairs with a wide end of the last call (_wide_pairs)
        self._extra_s = self._extra_wide = None

    def half_widths(self, s: np.ndarray) -> np.ndarray:
        """Window half-widths K (cells) of kernels of widths s (cells)."""
        return np.maximum(1, np.ceil(self.cutoff * s - 1e-9)).astype(np.int64)

    def _key(self, i, j, op):
        return (i * self.N + j) * _N_OPS + op

    def _part(self, i, j, op):
        """A pair list as ``(keys, i, j, op, distance)``, sorted by key."""
        key = self._key(i, j, op)
        order = np.argsort(key)
        i, j, op = i[order], j[order], op[order]
        dist = np.linalg.norm(self.x[i] - _image_positions(self.x[j], op, self.box), axis=1)
        return key[order], i, j, op, dist

    def pairs(self, s: np.ndarray):
        """``(i, j, op)`` of all overlapping (target, source) pairs for kernel widths s, both ways.

        Sorted by key (i N + j) 27 + op. Pairs of two narrowest kernels are found (and their
        distances computed) once; pairs that involve a wider kernel are searched from the wide
        droplets whose width changed since the last call (:meth:`_wide_pairs`).
        """
        if self._last_s is not None and np.array_equal(s, self._last_s):
            return self._last
        if self._static is None:
            reach = self.half_widths(np.full(self.N, self._s_narrow)) * self.box.spacing
            self._static = self._part(
                *find_pairs(self.tree, self.x, reach, np.arange(self.N), self.box)
            )
        wide = s > self._s_narrow * (1 + 1e-12)
        key, i, j, op, dist = self._static
        if wide.any():
            keep = ~(wide[i] | wide[j])
            extra = self._wide_pairs(s, wide)
            parts = [(a[keep], b) for a, b in zip(self._static, extra, strict=True)]
            key, i, j, op, dist = (np.concatenate(p) for p in parts)
            order = np.argsort(key, kind="stable")  # two sorted runs: a merge (keys are unique)
            key, i, j, op, dist = key[order], i[order], j[order], op[order], dist[order]
        else:
            self._extra = None
        self._last_s, self._last = s.copy(), (i, j, op)
        self._last_keys, self._dist = key, dist
        return self._last

    def _wide_pairs(self, s: np.ndarray, wide: np.ndarray):
        """The pairs with a wide end, as :meth:`_part` gives them, for widths s.

        Searched from the wide targets, plus the transposes (narrow target, wide source); wide-wide
        pairs are found from both ends, so a transpose is added only where its source was not
        searched. Incrementally: the pairs of the last call whose ends kept their widths are kept
        (the same pairs a full search finds: their reaches did not change), and only the droplets
        whose width changed are searched again -- the same sorted list as a full search, found in
        O(changed droplets). A droplet that narrowed back (rare) triggers the full search.
        """
        last = self._extra
        if last is None or (self._extra_wide & ~wide).any():
            search, (key, i, j, op, dist) = wide, (np.zeros(0, np.int64),) * 4 + (np.zeros(0),)
        else:
            search = (s != self._extra_s) & wide
            key, i, j, op, dist = last
            kept = ~(search[i] | search[j])
            key, i, j, op, dist = key[kept], i[kept], j[kept], op[kept], dist[kept]
        if search.any():
            reach = self.half_widths(s) * self.box.spacing
            wi, wj, wop = find_pairs(self.tree, self.x, reach, np.flatnonzero(search), self.box)
            ti, tj, top = wj, wi, _transpose_ops(wop, self.box.periodic)
            one_way = ~search[ti]
            new = self._part(
                np.concatenate([wi, ti[one_way]]),
                np.concatenate([wj, tj[one_way]]),
                np.concatenate([wop, top[one_way]]),
            )
            parts = [np.concatenate(p) for p in zip((key, i, j, op, dist), new, strict=True)]
            order = np.argsort(parts[0], kind="stable")
            key, i, j, op, dist = (a[order] for a in parts)
        self._extra, self._extra_s, self._extra_wide = (key, i, j, op, dist), s.copy(), wide.copy()
        return self._extra

    def _compute(self, i, j, op, s, tau):
        """Steady pair potentials (tau None) or their exact-stepping history sums.

        g(i, op j) = g(j, op' i) (the image operations are lattice isometries): each unordered
        pair is computed once.
        """
        top = _transpose_ops(op, self.box.periodic)
        key = (i * self.N + j) * _N_OPS + op
        tkey = (j * self.N + i) * _N_OPS + top
        first = key <= tkey
        ci, cj, cop = np.where(first, i, j), np.where(first, j, i), np.where(first, op, top)
        canon = np.where(first, key, tkey)
        _, pick, back = np.unique(canon, return_index=True, return_inverse=True)
        i, j, op = ci[pick], cj[pick], cop[pick]
        K = self.half_widths(s)
        width = 2 * int(K[np.concatenate([i, j])].max(initial=1))
        ja, wa = _windows(self.p[i], s[i], K[i], width)
        jb, wb = _windows(self.p[j], s[j], K[j], width)
        jb, wb = _image_windows(jb, wb, K[j], op, self.box.cells, self.box.periodic)
        c = [kernels.cross_correlation(ja[:, d], wa[:, d], jb[:, d], wb[:, d]) for d in range(3)]
        g = kernels.compute_self_potential(*c, points=_PAIR_POINTS)
        if tau is not None:
            g = kernels.compute_history_potential(*c, tau, g, points=_PAIR_POINTS // 3)
        return g[back.ravel()]

    def potentials(self, s: np.ndarray, tau: float | None):
        """Pairs ``(i, j, op)`` and their g_ij: steady (tau None) or history sums at step tau.

        Values are kept between calls and recomputed only for pairs whose widths changed.
        """
        i, j, op = self.pairs(s)  # sorted by key
        keys = self._last_keys
        # the values belong to the pair list of the last call unless pairs() made a new one
        if self._g_of is not self._last and (
            not np.array_equal(keys, self._keys)
            or not (np.array_equal(self._si, s[i]) and np.array_equal(self._sj, s[j]))
        ):
            # both key lists are sorted: a merge, not a binary search per key (the 1 mm box's
            # 1.6e6 pairs: 50 -> 10 ms a call; docs/validation_solver.md)
            pos = np.minimum(_merge_positions(self._keys, keys), max(len(self._keys) - 1, 0))
            hit = np.zeros(len(keys), bool)
            if len(self._keys):
                hit = (self._keys[pos] == keys) & (self._si[pos] == s[i]) & (self._sj[pos] == s[j])
            g = np.empty(len(keys))
            g[hit] = self._g[pos[hit]]
            miss = ~hit
            if miss.any():
                g[miss] = self._compute(i[miss], j[miss], op[miss], s, None)
            hist = {}
            for t, old in self._hist.items():
                new = np.full(len(keys), np.nan)
                new[hit] = old[pos[hit]]
                hist[t] = new
            self._keys, self._si, self._sj, self._g, self._hist = keys, s[i], s[j], g, hist
        self._g_of = self._last
        if tau is None:
            return i, j, op, self._g
        h = self._hist.get(tau)
        if h is None:
            if len(self._hist) > 32:
                self._hist.clear()
            h = self._hist[tau] = np.full(len(keys), np.nan)
        todo = np.isnan(h)
        if todo.any():
            h[todo] = self._compute(i[todo], j[todo], op[todo], s, tau)
        return i, j, op, h

    def point_potentials(self, i, j, op, radii) -> np.ndarray:
        """Point-point g_pp = h / (4 pi r) between droplet i and source op(j).

        r is the centre distance, but at least R_i + R_j: spheres closer than touching are
        outside the point-droplet model, and the bound keeps the flux system positive definite.
        """
        if i is not self._last[0]:
            raise ValueError("point_potentials takes the pair list of the last pairs() call")
        r = np.maximum(self._dist, radii[i] + radii[j])
        return self.box.spacing / (4.0 * math.pi * r)
