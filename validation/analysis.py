r"""Analysis of droplet configurations, in freud's pattern: configure, ``compute(...)``, read.

Empty input (no droplets, or too few for a statistic) gives NaN or empty arrays, never an exception.

* :class:`DropletStatistics` -- cavitated droplets (R > R_cav): count, density n, mean radius,
  standard deviation, polydispersity std/mean (SI Fig. [Polydispersity]).
* :class:`RadiusHistogram` -- histogram of radii.
* :class:`PairCorrelation` -- g(r) of cavitated droplets with the SI normalisation and a wall
  correction, and r scaled by the mean distance 2 [3/(4 pi n)]^(1/3).
* :class:`VoronoiVolumes` -- Voronoi cell volumes inside the box and their correlation with R
  (inset of Fig. [Exp_comparison]D).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull, Voronoi, cKDTree

from elastocav.geometry import mean_distance, sphere_radius

__all__ = [
    "DropletStatistics",
    "PairCorrelation",
    "RadiusHistogram",
    "VoronoiVolumes",
    "cavitated_mask",
    "mean_distance",
]


def cavitated_mask(radii, R_cav: float) -> np.ndarray:
    """Boolean mask of cavitated droplets, R > R_cav."""
    return np.asarray(radii, dtype=float) > R_cav


class DropletStatistics:
    """Count, density and size statistics of the cavitated droplets.

    Args:
        R_cav: radius above which a droplet counts as cavitated, in um.
        volume: system volume in um^3 (for the density n = count / volume).
    """

    def __init__(self, R_cav: float, volume: float):
        self.R_cav, self.volume = float(R_cav), float(volume)
        self.count, self.density = 0, math.nan
        self.mean_radius = self.std_radius = self.polydispersity = math.nan

    def compute(self, radii) -> DropletStatistics:
        """Statistics of ``radii`` (N,) in um."""
        R = np.asarray(radii, dtype=float).reshape(-1)
        big = R[cavitated_mask(R, self.R_cav)]
        self.count = int(big.size)
        self.density = self.count / self.volume
        if big.size:
            self.mean_radius = float(big.mean())
            self.std_radius = float(big.std())
            self.polydispersity = self.std_radius / self.mean_radius
        else:
            self.mean_radius = self.std_radius = self.polydispersity = math.nan
        return self


class RadiusHistogram:
    """Histogram of droplet radii on fixed bins.

    Args:
        bins: number of bins.
        r_range: ``(r_min, r_max)`` in um.
    """

    def __init__(self, bins: int, r_range: tuple[float, float]):
        self.bin_edges = np.linspace(r_range[0], r_range[1], int(bins) + 1)
        self.bin_centers = 0.5 * (self.bin_edges[1:] + self.bin_edges[:-1])
        self.counts = np.zeros(int(bins), dtype=int)
        self.density = np.full(int(bins), math.nan)

    def compute(self, radii) -> RadiusHistogram:
        """Counts (and probability density; NaN when empty) of ``radii``."""
        R = np.asarray(radii, dtype=float).reshape(-1)
        self.counts, _ = np.histogram(R, bins=self.bin_edges)
        total = self.counts.sum()
        width = np.diff(self.bin_edges)
        self.density = self.counts / (total * width) if total else np.full(len(width), math.nan)
        return self


def _cube_covariogram(r: np.ndarray, L: float) -> np.ndarray:
    r"""Isotropic covariogram of the cube: mean overlap volume of the cube and its shift by r,

    .. math:: \gamma(r) = L^3 - \tfrac32 L^2 r + \tfrac{2}{\pi} L r^2 - \tfrac{1}{4\pi} r^3
              \quad (0 \le r \le L),

    from the sphere averages <|u_x|> = 1/2, <|u_x u_y|> = 2/(3 pi), <|u_x u_y u_z|> = 1/(4 pi).
    """
    r = np.asarray(r, dtype=float)
    return L**3 - 1.5 * L**2 * r + (2.0 / math.pi) * L * r**2 - r**3 / (4.0 * math.pi)


class PairCorrelation:
    r"""Pair correlation g(r) of points in the box (SI section "Pair correlation function").

    The SI estimator is :math:`g = h(r) V/(4\pi N^2 r^2 \Delta r)` with h the histogram of the
    N(N-1) ordered pair distances. We use its exact finite-N, wall-corrected form

    .. math:: g(r_b) = \frac{h_b}{N(N-1)\int_b 4\pi r^2 \gamma(r)/V^2\,dr},

    where gamma(r) is the cube's covariogram (no-flux walls: pairs near walls are missing) and
    gamma = V for periodic boxes (minimum-image distances, r_max <= L/2). For N >> 1 and r << L it
    reduces to the SI formula. Uniform random points give g = 1 at every r.

    Args:
        bins: number of bins in [0, r_max].
        r_max: largest distance in um (<= L; <= L/2 for periodic boxes).
        box_length: L in um.
        periodic: periodic box (minimum image) instead of walls.
    """

    def __init__(self, bins: int, r_max: float, box_length: float, periodic: bool = False):
        limit = box_length / 2 if periodic else box_length
        if not (0 < r_max <= limit * (1 + 1e-12)):
            raise ValueError(f"parameter r_max={r_max!r} outside the allowed range (0, {limit}]")
        self.L, self.periodic = float(box_length), periodic
        self.bin_edges = np.linspace(0.0, r_max, int(bins) + 1)
        self.bin_centers = 0.5 * (self.bin_edges[1:] + self.bin_edges[:-1])
        self.pair_counts = np.zeros(int(bins), dtype=int)
        self.g = np.full(int(bins), math.nan)
        self.density, self.mean_distance = math.nan, math.nan
        self.scaled_bin_centers = np.full(int(bins), math.nan)

    def compute(self, points) -> PairCorrelation:
        """g(r) of ``points`` (N, 3) in um (e.g. positions of the cavitated droplets)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        N, V = len(pts), self.L**3
        self.density = N / V
        self.mean_distance = mean_distance(self.density)
        self.scaled_bin_centers = self.bin_centers / self.mean_distance
        r_max = self.bin_edges[-1]
        if N < 2:
            self.pair_counts = np.zeros(len(self.bin_centers), dtype=int)
            self.g = np.full(len(self.bin_centers), math.nan)
            return self
        if self.periodic:
            tree = cKDTree(np.mod(pts, self.L), boxsize=self.L)
        else:
            tree = cKDTree(pts)
        pairs = tree.query_pairs(r_max, output_type="ndarray")
        d = pts[pairs[:, 0]] - pts[pairs[:, 1]]
        if self.periodic:
            d -= self.L * np.round(d / self.L)
        dist = np.linalg.norm(d, axis=1)
        self.pair_counts = 2 * np.histogram(dist, bins=self.bin_edges)[0]  # ordered pairs
        # expected ordered-pair counts of uniform points, by Gauss-Legendre in each bin
        x, wq = np.polynomial.legendre.leggauss(8)
        lo, hi = self.bin_edges[:-1, None], self.bin_edges[1:, None]
        r = 0.5 * (hi - lo) * x[None, :] + 0.5 * (hi + lo)
        gamma = V if self.periodic else _cube_covariogram(r, self.L)
        shell = (0.5 * (hi - lo) * (wq[None, :] * 4.0 * math.pi * r**2 * gamma)).sum(axis=1)
        expected = N * (N - 1) * shell / V**2
        self.g = self.pair_counts / expected
        return self


class VoronoiVolumes:
    """Voronoi cell volumes of points in the box and their correlation with droplet radii.

    Walls: the points are mirrored across the six faces, which makes the Voronoi cells of the
    original points exactly their cells clipped to the box (volumes sum to L^3). Periodic: the 26
    periodic images are added.

    Args:
        box_length: L in um.
        periodic: periodic box instead of walls.
    """

    def __init__(self, box_length: float, periodic: bool = False):
        self.L, self.periodic = float(box_length), periodic
        self.volumes = np.zeros(0)
        self.voronoi_radii = np.zeros(0)
        self.correlation = math.nan

    def compute(self, points, radii=None) -> VoronoiVolumes:
        """Cell volumes of ``points`` (N, 3); with ``radii`` (N,), their Pearson correlation with
        the Voronoi radii (3 V_voro / (4 pi))^(1/3)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        N, L = len(pts), self.L
        self.correlation = math.nan
        if N == 0:
            self.volumes = self.voronoi_radii = np.zeros(0)
            return self
        if self.periodic:
            base = np.mod(pts, L)
            shifts = np.array(
                [(i, j, k) for i in (0, -1, 1) for j in (0, -1, 1) for k in (0, -1, 1)]
            )
            allpts = (base[None, :, :] + L * shifts[:, None, :]).reshape(-1, 3)
        else:
            mirrors = [pts]
            for axis in range(3):
                for wall in (0.0, L):
                    m = pts.copy()
                    m[:, axis] = 2 * wall - m[:, axis]
                    mirrors.append(m)
            allpts = np.concatenate(mirrors)
        vor = Voronoi(allpts)
        vols = np.empty(N)
        for i in range(N):
            region = vor.regions[vor.point_region[i]]
            vols[i] = ConvexHull(vor.vertices[region]).volume
        self.volumes = vols
        self.voronoi_radii = sphere_radius(vols)
        if radii is not None and N >= 2:
            R = np.asarray(radii, dtype=float).reshape(-1)
            if np.std(R) > 0 and np.std(self.voronoi_radii) > 0:
                self.correlation = float(np.corrcoef(R, self.voronoi_radii)[0, 1])
        return self
