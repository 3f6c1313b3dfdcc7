# SPDX-License-Identifier: GPL-3.0-or-later
"""The metadata's density histogram (the panel's transfer-function plot): numpy's histogram of the active
voxels' densities, bit for bit, counted a block of slices at a time."""

from __future__ import annotations

import numpy as np

from npr_anatomy_addon.volume import normalise


def _numpys(density, active, every):
    hist, _ = np.histogram(density[active][::every], bins=64, range=(0.0, 1.0))
    return (hist / hist.max()).round(4).tolist()


def test_the_histogram_is_numpys_over_every_active_voxel_and_over_a_stride_sample(monkeypatch):
    """Densities in [0, 1] with the bins' own edges (k / 64, 1 and the floats just below them) among them,
    blocks of slices smaller than the scan, every voxel and every 7th active one."""
    rng = np.random.default_rng(5)
    density = rng.random((40, 96, 96), dtype=np.float32)
    edges = np.arange(65, dtype=np.float32) / 64
    flat = density.reshape(-1)
    flat[: 3 * 65] = np.concatenate([edges, np.nextafter(edges, np.float32(0)), np.zeros(65, np.float32)])
    active = rng.random(density.shape) < 0.6
    active.reshape(-1)[: 3 * 65] = True
    monkeypatch.setattr(normalise, "BLOCK_VOXELS", 5 * 96 * 96)  # 8 blocks
    fraction = float(np.count_nonzero(active)) / active.size
    assert normalise.density_histogram(density, active, fraction) == _numpys(density, active, 1)
    every = 7
    monkeypatch.setattr(normalise, "HISTOGRAM_SAMPLE", int(fraction * density.size) // every)
    assert normalise.density_histogram(density, active, fraction) == _numpys(density, active, every)
