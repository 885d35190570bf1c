r"""Droplet-grid coupling kernels and their lattice self-potentials.

A droplet exchanges material with the grid through a separable kernel of weights w_j (sum 1): it
reads :math:`c_\mathrm{read} = \sum_j w_j c_j` and removes :math:`q\,\Delta t\, w_j / h^3` from
cell j. Two kernels:

* ``point``: all weight in the cell that contains the droplet (the paper's delta sink);
* ``gaussian``: a sampled Gaussian of width s cells per axis, cut at ``cutoff * s`` and normalised.

The self-potential of a kernel is the field its own unit sink creates at itself, read with the same
kernel. On the infinite lattice, with :math:`-\nabla_h^2 G = \delta/h^3`,

.. math:: G_{ww} = \sum_{jk} w_j G(j-k) w_k
          = \frac{1}{h}\int_0^\infty \prod_{d=1}^3 f_d(\tau)\,d\tau,
          \qquad f_d(\tau) = \sum_m A_d(m)\, e^{-2\tau} I_m(2\tau),

where :math:`A_d` is the autocorrelation of the weights along axis d and
:math:`e^{-2\tau}I_m(2\tau)` is the 1D lattice heat kernel at :math:`\tau = Dt/h^2` (so
:math:`\prod_d f_d(Dt/h^2)/h^3` is the kernel-read response at time t to a unit mass released at
t = 0). For the point kernel this is Watson's integral, 0.252731/h.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.special

try:  # optional (extra 'fast'): compiled gather and scatter (numpy does the same, slower)
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None

__all__ = [
    "WATSON_G0",
    "compute_gaussian_weights",
    "compute_history_potential",
    "compute_point_weights",
    "compute_self_potential",
    "compute_step_potentials",
    "cross_correlation",
    "fold_indices",
    "gather",
    "gather_numpy",
    "scatter",
    "scatter_add",
    "scatter_add_numpy",
]

#: Lattice Green's function of -Laplacian (7-point, unit spacing) at the origin (Watson's integral).
WATSON_G0 = 0.2527310098

_TAU_MIN = 1e-9
_TAU_MAX = 1e7
_N_QUAD = 480


def compute_point_weights(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell index (N, 1) and weight 1 (N, 1) of the cell containing index-space positions ``p``.

    ``p = x/h - 1/2`` (cell j has its centre at p = j).
    """
    start = np.floor(p + 0.5).astype(np.int64)
    return start[:, None], np.ones((p.size, 1))


def compute_gaussian_weights(p: np.ndarray, s: np.ndarray, half_width: int):
    """Sampled, normalised 1D Gaussian weights around index-space positions ``p``.

    Args:
        p: positions in index space (N,), ``x/h - 1/2``.
        s: widths in cells (N,).
        half_width: K; the window holds the 2K cells floor(p)-K+1 ... floor(p)+K.

    Returns:
        ``(j, w)``: unfolded cell indices and weights, both (N, 2K).
    """
    offsets = np.arange(-half_width + 1, half_width + 1)
    j = np.floor(p).astype(np.int64)[:, None] + offsets[None, :]
    w = np.exp(-0.5 * ((j - p[:, None]) / s[:, None]) ** 2)
    w /= w.sum(axis=1, keepdims=True)
    return j, w


def fold_indices(j: np.ndarray, n: int, periodic: bool) -> np.ndarray:
    """Map unfolded cell indices into [0, n): wrap (periodic) or mirror at the walls (no flux).

    Mirroring the half-sample symmetric way (index -1 -> 0, n -> n-1) is the image construction of
    the no-flux boundary; it keeps every weight inside the box, so exchange conserves material.
    """
    if periodic:
        return np.mod(j, n)
    m = np.mod(j, 2 * n)
    return np.where(m < n, m, 2 * n - 1 - m)


def _flat(jx, jy, jz, n):
    return (jx[:, :, None, None] * n + jy[:, None, :, None]) * n + jz[:, None, None, :]


def _product(wx, wy, wz):
    return wx[:, :, None, None] * wy[:, None, :, None] * wz[:, None, None, :]


def gather(field_flat: np.ndarray, flat: np.ndarray, wprod: np.ndarray) -> np.ndarray:
    """Kernel reads sum_j w_j c_j for each droplet; ``flat`` and ``wprod`` have shape (N, M).

    Compiled with numba when it is installed: each row summed in the order of its cells, with
    no (N, M) temporary of field values (12e6 of them in a 1 mm box); numpy's einsum orders its
    sums by the SIMD width, so the two agree to rounding (a few ulp of the read), not to the bit.
    """
    if numba is None or not len(flat):
        return gather_numpy(field_flat, flat, wprod)
    out = np.empty(len(flat))
    _gather(field_flat, flat, wprod, out)
    return out


def gather_numpy(field_flat: np.ndarray, flat: np.ndarray, wprod: np.ndarray) -> np.ndarray:
    """:func:`gather` in numpy (the reference of the compiled one)."""
    return np.einsum("ij,ij->i", field_flat[flat], wprod)


def scatter_add_numpy(out: np.ndarray, flat: np.ndarray, wprod: np.ndarray, amounts) -> None:
    """:func:`scatter_add` in numpy (the reference of the compiled one)."""
    out += np.bincount(flat.ravel(), weights=(amounts[:, None] * wprod).ravel(), minlength=out.size)


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _accumulate(out, flat, wprod, amounts):  # pragma: no cover - compiled
        # the order of numpy's bincount: rows, then the cells of a row
        for i in range(flat.shape[0]):
            a = amounts[i]
            if a != 0.0:  # adds nothing (padding; a wide droplet's row in the static group)
                for m in range(flat.shape[1]):
                    out[flat[i, m]] += a * wprod[i, m]

    @numba.njit(cache=True, nogil=True)
    def _gather(field_flat, flat, wprod, out):  # pragma: no cover - compiled
        for i in range(flat.shape[0]):
            s = 0.0
            for m in range(flat.shape[1]):
                s += field_flat[flat[i, m]] * wprod[i, m]
            out[i] = s


def scatter_add(out: np.ndarray, flat: np.ndarray, wprod: np.ndarray, amounts) -> None:
    """``out += bincount(...)``: ``amounts[i] * w_ij`` added at cells ``flat[i, j]``, in place.

    Compiled with numba when it is installed (no full-size temporaries): each product is added
    to its cell in bincount's order (rows, then the cells of a row), so into a zero ``out`` the
    result is bit for bit numpy's (:func:`scatter_add_numpy`); onto a field it agrees to
    rounding (numpy forms the group's sums first, then adds them).
    """
    if numba is None or not len(flat):
        scatter_add_numpy(out, flat, wprod, amounts)
        return
    _accumulate(out, flat, wprod, np.ascontiguousarray(amounts, dtype=float))


def scatter(size: int, flat: np.ndarray, wprod: np.ndarray, amounts: np.ndarray) -> np.ndarray:
    """Flat field of length ``size`` with ``amounts[i] * w_ij`` added at cells ``flat[i, j]``."""
    out = np.zeros(size)
    scatter_add(out, flat, wprod, amounts)
    return out


def compute_flat(jx, jy, jz, wx, wy, wz, n: int, periodic: bool):
    """Flattened folded cell indices and 3D weight products, each (N, Wx*Wy*Wz).

    The indices are int32 where the grid allows (n^3 < 2^31): half the memory and the memory
    traffic of every gather and scatter (1.5e8 bytes less per array in a 1 mm box at h 5 um).
    """
    fx, fy, fz = (fold_indices(j, n, periodic) for j in (jx, jy, jz))
    k = len(jx)
    m = wx.shape[1] * wy.shape[1] * wz.shape[1]
    flat = _flat(fx, fy, fz, n).reshape(k, m)
    if n**3 < 2**31:
        flat = flat.astype(np.int32)
    return flat, _product(wx, wy, wz).reshape(k, m)


def autocorrelation(w: np.ndarray) -> np.ndarray:
    """Folded autocorrelation of 1D weights (N, W): a_0 = sum w^2, a_m = 2 sum_j w_j w_{j+m}."""
    W = w.shape[1]
    a = np.empty_like(w)
    a[:, 0] = np.einsum("ij,ij->i", w, w)
    for m in range(1, W):
        a[:, m] = 2.0 * np.einsum("ij,ij->i", w[:, :-m], w[:, m:])
    return a


def cross_correlation(ja: np.ndarray, wa: np.ndarray, jb: np.ndarray, wb: np.ndarray) -> np.ndarray:
    """Folded cross-correlation of 1D kernels a, b over the distance |m| between their cells.

    ``ja``, ``jb`` (P,) are the unfolded indices of the first cells of the windows, ``wa`` (P, Wa)
    and ``wb`` (P, Wb) the weights. Returns c (P, M) with c_m = sum over cell pairs x, y at
    distance |x - y| = m of wa_x wb_y; for a = b this is :func:`autocorrelation` (padded). The
    lattice potential of two kernels depends on their weights only through these folded arrays,
    because the lattice heat kernel e^{-2 tau} I_m(2 tau) depends on |m| only.
    """
    P, Wa, Wb = wa.shape[0], wa.shape[1], wb.shape[1]
    if P == 0:
        return np.zeros((0, 1))
    lag = np.abs(
        (jb - ja)[:, None, None] + np.arange(Wb)[None, None, :] - np.arange(Wa)[None, :, None]
    )
    M = int(lag.max()) + 1
    rows = np.arange(P)[:, None, None] * M + lag
    outer = wa[:, :, None] * wb[:, None, :]
    return np.bincount(rows.ravel(), weights=outer.ravel(), minlength=P * M).reshape(P, M)


_TABLES: dict[tuple[float, float, int], np.ndarray] = {}


def _heat_table(W: int, taus: np.ndarray) -> np.ndarray:
    """Lattice heat kernels e^{-2 tau} I_m(2 tau), m < W (rows), at taus (columns); cached.

    The quadratures reuse few tau grids, and Bessel evaluations dominate the cost otherwise.
    """
    key = (float(taus[0]), float(taus[-1]), taus.size)
    table = _TABLES.get(key)
    if table is None or table.shape[0] < W:
        if len(_TABLES) > 256:
            _TABLES.clear()
        rows = max(W, 0 if table is None else table.shape[0])
        table = _TABLES[key] = scipy.special.ive(np.arange(rows)[:, None], 2.0 * taus[None, :])
    return table


def _overlap(ax, ay, az, taus: np.ndarray) -> np.ndarray:
    """prod_d f_d(tau) for each droplet (rows) and time tau (columns) (numpy; the reference of
    the compiled :func:`_weighted_overlap`).

    The products with the heat-kernel table go through ``np.einsum`` (no BLAS): each row is then
    the same sum in the same order whatever batch it comes in. With BLAS (``@``) it was not --
    OpenBLAS picks kernels and thread splits by the shape, so a kernel's or pair's potential
    could differ in the last bit between a batch of the changed ones (an uninterrupted run) and
    a batch of all (a resumed one): the Fig. 3 set in a 60 um box at h = 2 um resumed from steps
    250, 300 or 350 of 407 differed by 3e-15 um, and OpenBLAS's threads made thin products 2-7x
    slower on the loaded 2-core machine (12000 x 4 x 40: 74 ms).
    """
    W = max(ax.shape[1], ay.shape[1], az.shape[1])
    table = _heat_table(W, taus)
    out = np.einsum("ij,jk->ik", ax, table[: ax.shape[1]])
    for a in (ay, az):
        out *= np.einsum("ij,jk->ik", a, table[: a.shape[1]])
    return out


_ROWS = 8192  # kernels per block of the numpy quadratures: rows x points temporaries stay small


def _weighted_overlap(ax, ay, az, taus: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``sum_k weights[r, k] prod_d f_d(taus[k])`` for each row: (N, R), weights (R, P).

    Every quadrature of this module is such a weighted sum over its nodes taus. Compiled with
    numba when it is installed: one row at a time (no rows x points temporaries; a 1 mm box has
    1.9e5 kernels and ~1e6 pairs), each row's arithmetic independent of the batch, as with
    einsum (see :func:`_overlap`), so a resumed run repeats the uninterrupted run's bits. numpy
    (in blocks of ``_ROWS`` rows) otherwise; the two agree to rounding.
    """
    W = max(ax.shape[1], ay.shape[1], az.shape[1])
    table = _heat_table(W, taus)
    if numba is not None:
        out = np.empty((len(ax), len(weights)))
        _weighted_overlap_compiled(ax, ay, az, table, weights, out)
        return out
    blocks = [
        np.einsum("ik,rk->ir", _overlap(*(a[k : k + _ROWS] for a in (ax, ay, az)), taus), weights)
        for k in range(0, len(ax), _ROWS)
    ]
    return np.concatenate(blocks) if blocks else np.zeros((0, len(weights)))


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _row_heat(a, i, table, out):  # pragma: no cover - compiled
        # out[k] = f_d(tau_k) = sum_m a[i, m] table[m, k], in the order of m (the loop over k
        # vectorises)
        out[:] = 0.0
        for m in range(a.shape[1]):
            c = a[i, m]
            for k in range(out.size):
                out[k] += c * table[m, k]

    @numba.njit(cache=True, nogil=True)
    def _weighted_overlap_compiled(ax, ay, az, table, weights, out):  # pragma: no cover
        P = table.shape[1]
        f, g, h = np.empty(P), np.empty(P), np.empty(P)
        for i in range(ax.shape[0]):
            _row_heat(ax, i, table, f)
            _row_heat(ay, i, table, g)
            _row_heat(az, i, table, h)
            for r in range(weights.shape[0]):
                s = 0.0
                for k in range(P):
                    s += weights[r, k] * (f[k] * g[k] * h[k])
                out[i, r] = s


def _log_nodes(tau_end: float, points: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes taus of the trapezoid rule in u = log(tau) from _TAU_MIN to tau_end, and the
    weights of int f dtau = int f tau du at them (tau times the trapezoid weights in u)."""
    u = np.linspace(math.log(_TAU_MIN), math.log(tau_end), points)
    taus = np.exp(u)
    d = np.diff(u)
    w = np.zeros(points)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return taus, w * taus


def _integral(ax, ay, az, tau_end: float, points: int = _N_QUAD) -> np.ndarray:
    """int_0^tau_end prod_d f_d dtau by the trapezoid rule in log(tau) (integrand ~ tau near 0)."""
    taus, w = _log_nodes(tau_end, points)
    head = _TAU_MIN * (ax[:, 0] * ay[:, 0] * az[:, 0])  # int_0^tau_min of ~constant
    return head + _weighted_overlap(ax, ay, az, taus, w[None, :])[:, 0]


def compute_self_potential(ax, ay, az, points: int = _N_QUAD) -> np.ndarray:
    """Dimensionless self-potential g = h G_ww of kernels with folded autocorrelations a (N, W).

    The same integral with folded cross-correlations (:func:`cross_correlation`) of two kernels
    a, b is their lattice pair potential h G_ab, the field that b's unit sink leaves in a's read.

    Adds the continuum tail int_T^inf (4 pi tau)^(-3/2) dtau = 2 / ((4 pi)^(3/2) sqrt(T)).
    ``points``: quadrature nodes in log(tau); 480 give 1e-9 (Watson's integral), 120 give
    1e-5 (measured on 400 pairs of Gaussians of widths 1-6 cells against 480).
    """
    tail = 2.0 / ((4.0 * math.pi) ** 1.5 * math.sqrt(_TAU_MAX))
    return _integral(ax, ay, az, _TAU_MAX, points) + tail


def compute_history_potential(
    ax, ay, az, tau: float, g_self: np.ndarray, terms: int = 24, points: int = _N_QUAD // 3
):
    r"""Dimensionless self-field of a steady sink under exact stepping with step tau = D dt/h^2.

    Stepping (exchange, then exact diffusion over dt) with a constant sink q leaves at the next read

    .. math:: \delta c_\mathrm{read} = -\frac{q}{Dh}\,\tau\sum_{n\ge1}\prod_d f_d(n\tau)
              \equiv -\frac{q}{Dh}\,g_\mathrm{hist}(\tau),

    computed as :math:`g_\mathrm{self} - [\int_0^{(M+1/2)\tau} - \tau\sum_{n=1}^{M}]` (midpoint
    rule for the smooth tail n > M). Tends to g_self as tau -> 0. With cross-correlations and the
    pair potential in place of g_self, the same sum is the pair's history field.
    """
    n = np.arange(1, terms + 1) * tau
    partial_sum = _weighted_overlap(ax, ay, az, n, np.full((1, terms), tau))[:, 0]
    # fewer points suffice here: the result is a small correction to g_self
    head = _integral(ax, ay, az, min((terms + 0.5) * tau, _TAU_MAX), points=points)
    return g_self - (head - partial_sum)


def compute_step_potentials(ax, ay, az, tau: float, points: int = _N_QUAD // 3):
    r"""Self-field at the read left by one exponential step tau = D dt/h^2 of a sink, per unit rate.

    A sink released continuously over the step (the exponential integrator's
    :math:`\Delta t\,\varphi_1`) with rate :math:`r_0 + (r_1 - r_0)\,s/\Delta t` leaves at the
    read at the end of the step :math:`-\frac{1}{Dh}\,[r_0 G_1 + (r_1 - r_0) G_2]`, with

    .. math:: G_1(\tau) = \int_0^\tau \prod_d f_d(u)\,du,\qquad
              G_2(\tau) = \int_0^\tau \prod_d f_d(u)\,(1 - u/\tau)\,du

    (u: time since release). G_1 tends to the self-potential g as tau -> oo (a steady sink)
    and to tau a_0 as tau -> 0. Returns ``(G1, G2)``.
    """
    taus, w = _log_nodes(min(tau, _TAU_MAX), points)
    G = _weighted_overlap(ax, ay, az, taus, np.stack([w, w * (1.0 - taus / tau)]))
    head = _TAU_MIN * (ax[:, 0] * ay[:, 0] * az[:, 0])
    return head + G[:, 0], head + G[:, 1]
