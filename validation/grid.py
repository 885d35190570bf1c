"""The simulation box and its regular grid: cells, the 7-point Laplacian and its exact propagator.

The box is the cube [0, L)^3 cut into n^3 cubic cells of side h = L/n; cell j has its centre at
(j + 1/2) h. Two boundary conditions:

* no-flux walls (default): ghost cells mirror the boundary cells (c_{-1} = c_0, c_n = c_{n-1}), so
  the discrete flux through a wall vanishes and the total material sum(c) h^3 is conserved;
* periodic: indices wrap.

The cosine transform of type II diagonalises the no-flux 7-point Laplacian exactly (half-sample
symmetric extension), the discrete Fourier transform the periodic one. Eigenvalues per axis:

.. math:: \\lambda_k = \\frac{4}{h^2}\\sin^2\\!\\frac{\\pi k}{2n}\\ (\\text{no flux}),\\qquad
          \\lambda_k = \\frac{4}{h^2}\\sin^2\\!\\frac{\\pi k}{n}\\ (\\text{periodic}),

so :func:`make_propagator` integrates dc/dt = D Laplacian_h c exactly over any dt (the semi-discrete
system that the explicit scheme approximates with forward Euler).
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass

import numpy as np
import scipy.fft

__all__ = ["Box", "SpectralDiffusion", "laplacian", "make_propagator"]


@dataclass(frozen=True, kw_only=True)
class Box:
    """A cubic simulation box with a regular grid."""

    length: float
    """L: side of the cube, in um."""
    spacing: float
    """h: grid spacing, in um; L/h must be a whole number of cells."""
    periodic: bool = False
    """True: periodic boundaries; False (default): no-flux walls."""

    def __post_init__(self) -> None:
        for name in ("length", "spacing"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(
                    f"parameter {name}={value!r} outside the allowed range: finite > 0"
                )
            object.__setattr__(self, name, float(value))
        n = self.length / self.spacing
        if abs(n - round(n)) > 1e-9 * n or round(n) < 1:
            raise ValueError(
                f"parameter spacing={self.spacing!r}: L/h = {n} must be a whole number >= 1"
            )

    @property
    def cells(self) -> int:
        """Number n of cells along each axis."""
        return round(self.length / self.spacing)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Shape (n, n, n) of the field array."""
        return (self.cells,) * 3

    @property
    def volume(self) -> float:
        """V = L^3, in um^3."""
        return self.length**3

    @property
    def cell_volume(self) -> float:
        """h^3, in um^3."""
        return self.spacing**3


def laplacian(c: np.ndarray, box: Box) -> np.ndarray:
    """The 7-point Laplacian of ``c`` (plain numpy), with the box's boundary condition."""
    out = -6.0 * c
    for axis in range(3):
        if box.periodic:
            out += np.roll(c, 1, axis=axis)
            out += np.roll(c, -1, axis=axis)
            continue
        # no flux: ghost cells mirror the boundary cells (the missing neighbour is the cell itself)
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        lo, hi = tuple(lo), tuple(hi)
        out[hi] += c[lo]
        out[lo] += c[hi]
        first = [slice(None)] * 3
        last = [slice(None)] * 3
        first[axis], last[axis] = slice(0, 1), slice(-1, None)
        out[tuple(first)] += c[tuple(first)]
        out[tuple(last)] += c[tuple(last)]
    out /= box.spacing**2
    return out


def _eigenvalues(box: Box, half: bool) -> np.ndarray:
    """Eigenvalues of -Laplacian_h as a broadcastable (n, n, n or n//2+1) array."""
    n, h = box.cells, box.spacing
    if box.periodic:
        k = np.arange(n)
        lam = 4.0 / h**2 * np.sin(np.pi * k / n) ** 2
        lam_last = lam[: n // 2 + 1] if half else lam
    else:
        k = np.arange(n)
        lam = 4.0 / h**2 * np.sin(np.pi * k / (2 * n)) ** 2
        lam_last = lam
    return lam[:, None, None] + lam[None, :, None] + lam_last[None, None, :]


def make_propagator(box: Box, D: float):
    """Return ``propagate(c, dt) -> c'``: the exact solution of dc/dt = D Laplacian_h c after dt.

    Unconditionally stable; the k = 0 mode (total material) is multiplied by exp(0) = 1 exactly.
    """
    lam = _eigenvalues(box, half=True)
    cache: dict[float, np.ndarray] = {}

    def factor(dt: float) -> np.ndarray:
        f = cache.get(dt)
        if f is None:
            if len(cache) > 64:
                cache.clear()
            f = np.exp(-D * dt * lam)
            cache[dt] = f
        return f

    if box.periodic:

        def propagate(c: np.ndarray, dt: float) -> np.ndarray:
            spec = scipy.fft.rfftn(c, workers=1)
            spec *= factor(dt)
            return scipy.fft.irfftn(spec, s=c.shape, workers=1)

    else:

        def propagate(c: np.ndarray, dt: float) -> np.ndarray:
            spec = scipy.fft.dctn(c, type=2, norm="ortho", workers=1)
            spec *= factor(dt)
            return scipy.fft.idctn(spec, type=2, norm="ortho", workers=1)

    return propagate


_CACHED_STEP_SIZES = 6
#: memory the cached factors may take: a 1 mm box at h = 5 um (8e6 modes) keeps 2 step sizes
#: (3 x 64 MB each) instead of 6 (1.15 GB); a miss costs about one transform's time
_CACHE_BYTES = 2**29


class SpectralDiffusion:
    r"""The 7-point diffusion operator in its eigenbasis, for exponential integrators.

    ``forward`` / ``inverse`` are the orthonormal cosine transform (no-flux walls) or the real
    Fourier transform (periodic); :meth:`factors` gives, per mode with
    :math:`z = -D\lambda_k\,\Delta t`, :math:`e^z - 1` and
    :math:`\varphi_1(z) = (e^z - 1)/z`, :math:`\varphi_2(z) = (e^z - 1 - z)/z^2` (with their
    limits 1 and 1/2 at z = 0, so the k = 0 mode -- the total material -- changes by exactly
    dt times the mean source). They are computed with ``expm1`` and a Taylor series for small
    |z| (no cancellation) and cached per dt.

    Args:
        box: the grid.
        D: diffusivity in um^2/s.
        workers: threads of scipy.fft (-1: all cores).
        dtype: float64 or float32: the precision of the transforms and factors.
    """

    def __init__(self, box: Box, D: float, *, workers: int = -1, dtype=np.float64):
        self.box, self.D, self.workers, self.dtype = box, D, workers, np.dtype(dtype)
        self._lam = _eigenvalues(box, half=True).astype(self.dtype)
        self._cache: collections.OrderedDict = collections.OrderedDict()  # dt -> factors, LRU
        per_step = 3 * self._lam.size * self.dtype.itemsize
        self._cache_size = max(2, min(_CACHED_STEP_SIZES, _CACHE_BYTES // per_step))

    def forward(self, c: np.ndarray, *, overwrite: bool = False) -> np.ndarray:
        """Field -> modes. ``overwrite``: ``c`` may be destroyed (the cosine transform then
        works in its memory: the same bits, no new grid)."""
        if self.box.periodic:
            return scipy.fft.rfftn(c, workers=self.workers, overwrite_x=overwrite)
        return scipy.fft.dctn(c, type=2, norm="ortho", workers=self.workers, overwrite_x=overwrite)

    def inverse(self, spec: np.ndarray, *, overwrite: bool = False) -> np.ndarray:
        """Modes -> field (``overwrite`` as in :meth:`forward`)."""
        if self.box.periodic:
            return scipy.fft.irfftn(
                spec, s=self.box.shape, workers=self.workers, overwrite_x=overwrite
            )
        return scipy.fft.idctn(
            spec, type=2, norm="ortho", workers=self.workers, overwrite_x=overwrite
        )

    def factors(
        self, dt: float, *, cache: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(exp(z) - 1, phi1(z), phi2(z))`` per mode for the step dt.

        ``cache``: keep them for the next calls with the same dt (the 6 step sizes used last, fewer
        where they would take more than 512 MiB: the step control moves along a ladder of sizes,
        so few are in use at a time; 18 doubles per cell at most); pass False for a one-off dt, e.g. a step shortened to land on a time.
        """
        f = self._cache.get(dt)
        if f is not None:
            self._cache.move_to_end(dt)
        else:
            f = tuple(a.astype(self.dtype, copy=False) for a in self._phi_functions(dt))
            if cache:
                self._cache[dt] = f
                if len(self._cache) > self._cache_size:
                    self._cache.popitem(last=False)
        return f

    def _phi_functions(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(exp(z) - 1, phi1(z), phi2(z))`` in float64, z = -D lambda dt.

        The Taylor series (to z^3 below |z| = 1e-3: relative error < 1e-13) is evaluated on those
        few modes only: a cube (``pow``) over the whole grid cost more than two transforms.
        """
        z = -self.D * dt * self._lam.astype(float)
        em1 = np.expm1(z)
        small = np.abs(z) < 1e-3
        zs = np.where(small, 1.0, z)
        phi1 = em1 / zs
        phi2 = (em1 - z) / zs**2
        z = z[small]
        phi1[small] = 1 + z / 2 + z**2 / 6 + z**3 / 24
        phi2[small] = 0.5 + z / 6 + z**2 / 24 + z**3 / 120
        return em1, phi1, phi2
