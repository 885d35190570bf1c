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

__all__ = [
    "WATSON_G0",
    "compute_gaussian_weights",
    "compute_history_potential",
    "compute_point_weights",
    "compute_self_potential",
    "fold_indices",
    "gather",
    "scatter",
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
    """Kernel reads sum_j w_j c_j for each droplet; ``flat`` and ``wprod`` have shape (N, M)."""
    return np.einsum("ij,ij->i", field_flat[flat], wprod)


def scatter(size: int, flat: np.ndarray, wprod: np.ndarray, amounts: np.ndarray) -> np.ndarray:
    """Flat field of length ``size`` with ``amounts[i] * w_ij`` added at cells ``flat[i, j]``."""
    return np.bincount(flat.ravel(), weights=(amounts[:, None] * wprod).ravel(), minlength=size)


def compute_flat(jx, jy, jz, wx, wy, wz, n: int, periodic: bool):
    """Flattened folded cell indices and 3D weight products, each (N, Wx*Wy*Wz)."""
    fx, fy, fz = (fold_indices(j, n, periodic) for j in (jx, jy, jz))
    k = len(jx)
    m = wx.shape[1] * wy.shape[1] * wz.shape[1]
    return _flat(fx, fy, fz, n).reshape(k, m), _product(wx, wy, wz).reshape(k, m)


def autocorrelation(w: np.ndarray) -> np.ndarray:
    """Folded autocorrelation of 1D weights (N, W): a_0 = sum w^2, a_m = 2 sum_j w_j w_{j+m}."""
    W = w.shape[1]
    a = np.empty_like(w)
    a[:, 0] = np.einsum("ij,ij->i", w, w)
    for m in range(1, W):
        a[:, m] = 2.0 * np.einsum("ij,ij->i", w[:, :-m], w[:, m:])
    return a


def _overlap(ax, ay, az, taus: np.ndarray) -> np.ndarray:
    """prod_d f_d(tau) for each droplet (rows) and time tau (columns)."""
    W = max(ax.shape[1], ay.shape[1], az.shape[1])
    table = scipy.special.ive(np.arange(W)[:, None], 2.0 * taus[None, :])
    out = np.ones((ax.shape[0], taus.size))
    for a in (ax, ay, az):
        out *= a @ table[: a.shape[1]]
    return out


def _integral(ax, ay, az, tau_end: float, points: int = _N_QUAD) -> np.ndarray:
    """int_0^tau_end prod_d f_d dtau by the trapezoid rule in log(tau) (integrand ~ tau near 0)."""
    u = np.linspace(math.log(_TAU_MIN), math.log(tau_end), points)
    taus = np.exp(u)
    vals = _overlap(ax, ay, az, taus) * taus[None, :]
    head = _TAU_MIN * (ax[:, 0] * ay[:, 0] * az[:, 0])  # int_0^tau_min of ~constant
    return head + np.trapezoid(vals, u, axis=1)


def compute_self_potential(ax, ay, az) -> np.ndarray:
    """Dimensionless self-potential g = h G_ww of kernels with folded autocorrelations a (N, W).

    Adds the continuum tail int_T^inf (4 pi tau)^(-3/2) dtau = 2 / ((4 pi)^(3/2) sqrt(T)).
    """
    tail = 2.0 / ((4.0 * math.pi) ** 1.5 * math.sqrt(_TAU_MAX))
    return _integral(ax, ay, az, _TAU_MAX) + tail


def compute_history_potential(ax, ay, az, tau: float, g_self: np.ndarray, terms: int = 24):
    r"""Dimensionless self-field of a steady sink under exact stepping with step tau = D dt/h^2.

    Stepping (exchange, then exact diffusion over dt) with a constant sink q leaves at the next read

    .. math:: \delta c_\mathrm{read} = -\frac{q}{Dh}\,\tau\sum_{n\ge1}\prod_d f_d(n\tau)
              \equiv -\frac{q}{Dh}\,g_\mathrm{hist}(\tau),

    computed as :math:`g_\mathrm{self} - [\int_0^{(M+1/2)\tau} - \tau\sum_{n=1}^{M}]` (midpoint
    rule for the smooth tail n > M). Tends to g_self as tau -> 0.
    """
    n = np.arange(1, terms + 1) * tau
    partial_sum = tau * _overlap(ax, ay, az, n).sum(axis=1)
    # fewer points suffice here: the result is a small correction to g_self
    head = _integral(ax, ay, az, min((terms + 0.5) * tau, _TAU_MAX), points=_N_QUAD // 3)
    return g_self - (head - partial_sum)
