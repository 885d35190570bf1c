"""
Checking a prediction with the 3D solver
========================================

The 3D many-droplet solver (:mod:`elastocav.validation`) has no model error left at h = 5 µm, but
one box counts only the droplets it holds. Here a tiny box (60 µm, a handful of cavitated droplets)
against the theory, and the HDF5 file it writes.
"""

# %%
import tempfile
from pathlib import Path

import h5py
import numpy as np

import elastocav
from elastocav import Parameters
from elastocav.theory import predict_density
from elastocav.validation import Box, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics

params = Parameters(alpha=4 * 1.864e-5)  # fast cooling: more droplets in a small box
box = Box(length=60.0, spacing=5.0)
droplets = sample_droplets(params, box.length, rng=1)
result = simulate_droplets(params, box, droplets, t_end=params.t_final)

stats = DropletStatistics(params.R_cav, box.volume).compute(result.final_radii)
theory = predict_density(params)
print(f"{len(droplets)} nucleated, {stats.count} cavitated")
print(f"3D: n = {stats.density:.2e} 1/um^3, mean R = {stats.mean_radius:.2f} um")
print(f"theory: n = {theory.n:.2e} 1/um^3, R_final = {theory.R_final:.2f} um")
print(f"Poisson error of the 3D count: {1 / np.sqrt(max(stats.count, 1)):.0%} relative")

# %%
# Every result saves to one HDF5 file: parameters, scalars and diagnostics as attributes, arrays as
# datasets, each with its unit.
path = result.save(Path(tempfile.mkdtemp()) / "tutorial_3d.h5")
with h5py.File(path) as h5:
    print("kind:", h5.attrs["kind"])
    for name, data in h5.items():
        if hasattr(data, "shape"):
            print(f"  {name:18s} {data.shape!s:14s} [{data.attrs['units']}]")
    print("  diagnostics:", dict(h5["diagnostics"].attrs))

# %%
# ``elastocav.load`` reads any result file back into the object that wrote it.
again = elastocav.load(path)
print(type(again).__name__, "radii at t_final:", np.round(np.sort(again.final_radii)[-5:], 2), "um")
