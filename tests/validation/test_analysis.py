"""Analysis: seeded statistical identities and empty-input behaviour."""

import math

import numpy as np
import pytest

from elastocav.validation.analysis import (
    DropletStatistics,
    PairCorrelation,
    RadiusHistogram,
    VoronoiVolumes,
    cavitated_mask,
    mean_distance,
)


@pytest.mark.parametrize("periodic", [False, True])
def test_pair_correlation_of_uniform_points_is_one(rng, periodic):
    L, N = 50.0, 3000
    pts = rng.uniform(0.0, L, size=(N, 3))
    pc = PairCorrelation(bins=20, r_max=L / 2, box_length=L, periodic=periodic).compute(pts)
    # first bin holds ~ N^2/2 * (4 pi/3) 1.25^3 / V ~ 300 pairs: relative noise ~ 6 %; later bins
    # hold thousands (noise < 2 %). 4 sigma of the first bin bounds every bin; the mean over bins
    # averages the noise to < 1 %; without the wall correction (walls) the mean would be ~ 30 % low.
    assert np.all(np.abs(pc.g - 1.0) < 0.25)
    assert abs(np.mean(pc.g) - 1.0) < 0.02
    assert pc.mean_distance == pytest.approx(2 * (3 * L**3 / (4 * math.pi * N)) ** (1 / 3))
    np.testing.assert_allclose(pc.scaled_bin_centers, pc.bin_centers / pc.mean_distance)


def test_pair_correlation_of_a_lattice_has_an_exclusion_hole():
    g = np.arange(5) * 10.0 + 5.0
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    pc = PairCorrelation(bins=10, r_max=25.0, box_length=50.0).compute(pts)
    assert np.all(pc.g[pc.bin_centers < 9.0] == 0.0)


def test_empty_input_gives_nan_and_empty():
    stats = DropletStatistics(R_cav=1.0, volume=1e3).compute([])
    assert stats.count == 0 and stats.density == 0.0 and math.isnan(stats.mean_radius)
    pc = PairCorrelation(bins=5, r_max=5.0, box_length=10.0).compute(np.zeros((1, 3)))
    assert np.isnan(pc.g).all()
    vor = VoronoiVolumes(box_length=10.0).compute(np.zeros((0, 3)))
    assert vor.volumes.size == 0 and math.isnan(vor.correlation)
    hist = RadiusHistogram(bins=4, r_range=(0.0, 2.0)).compute([])
    assert hist.counts.sum() == 0 and np.isnan(hist.density).all()
    assert math.isnan(mean_distance(0.0))


def test_droplet_statistics_counts_only_cavitated():
    R = np.array([0.1, 0.5, 2.0, 4.0])
    stats = DropletStatistics(R_cav=1.0, volume=100.0).compute(R)
    assert stats.count == 2 and stats.density == pytest.approx(0.02)
    assert stats.mean_radius == pytest.approx(3.0)
    assert stats.polydispersity == pytest.approx(1.0 / 3.0)
    np.testing.assert_array_equal(cavitated_mask(R, 1.0), [False, False, True, True])


def test_radius_histogram_density_integrates_to_one(rng):
    hist = RadiusHistogram(bins=10, r_range=(0.0, 1.0)).compute(rng.random(500))
    assert hist.counts.sum() == 500
    assert np.sum(hist.density * np.diff(hist.bin_edges)) == pytest.approx(1.0)


@pytest.mark.parametrize("periodic", [False, True])
def test_voronoi_volumes_tile_the_box(rng, periodic):
    L = 30.0
    pts = rng.uniform(0.0, L, size=(40, 3))
    R = rng.random(40)
    vor = VoronoiVolumes(box_length=L, periodic=periodic).compute(pts, radii=R)
    # 1e-9: cells of the mirrored/periodic construction tile the cube exactly (rounding only)
    assert vor.volumes.sum() == pytest.approx(L**3, rel=1e-9)
    assert -1.0 <= vor.correlation <= 1.0


def test_voronoi_single_point_owns_the_box():
    vor = VoronoiVolumes(box_length=10.0).compute(np.array([[2.0, 3.0, 7.0]]))
    assert vor.volumes[0] == pytest.approx(1e3, rel=1e-9)  # rounding only
