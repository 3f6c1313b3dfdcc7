# SPDX-License-Identifier: GPL-3.0-or-later
"""Volume-space abstraction filters, computed once on the density (not inside the ray loop).

- ``box``: mean over a (2r+1)^3 cube (SimpleITK Mean; edges replicate).
- ``bilateral``: SimpleITK's bilateral filter (domain sigma in voxels, range sigma in density).
- ``kuwahara``: the dissertation's 3D Kuwahara: of the eight overlapping octant cubes of side r+1
  that share the voxel as a corner, take the mean of the one with the lowest variance. No library
  has it; this one is vectorised with summed-volume tables (8 octants x 8 corner lookups, no Python
  loop over voxels). Edges replicate.

Arrays are numpy ``[z, y, x]``; results are float32.
"""

from __future__ import annotations

import numpy as np

from ..io.headers import itk

OCTANTS = [(sz, sy, sx) for sz in (0, 1) for sy in (0, 1) for sx in (0, 1)]  # 0: towards -, 1: towards +


def box(volume: np.ndarray, radius: int) -> np.ndarray:
    sitk = itk()
    img = sitk.GetImageFromArray(np.ascontiguousarray(volume, dtype=np.float32))
    return sitk.GetArrayFromImage(sitk.Mean(img, [int(radius)] * 3)).astype(np.float32)


def bilateral(volume: np.ndarray, domain_sigma: float = 1.5, range_sigma: float = 0.08) -> np.ndarray:
    sitk = itk()
    img = sitk.GetImageFromArray(np.ascontiguousarray(volume, dtype=np.float32))
    return sitk.GetArrayFromImage(sitk.Bilateral(img, float(domain_sigma), float(range_sigma))).astype(np.float32)


def _summed(a: np.ndarray) -> np.ndarray:
    s = np.zeros(tuple(n + 1 for n in a.shape), dtype=np.float64)
    s[1:, 1:, 1:] = a.cumsum(0).cumsum(1).cumsum(2)
    return s


def _box_sum(t, lo, hi, shape):
    """Sums over the boxes [lo + i, hi + i) (per axis, i = every voxel) from a summed-volume table."""
    total = 0.0
    for cz in (0, 1):
        for cy in (0, 1):
            for cx in (0, 1):
                z0 = hi[0] if cz else lo[0]
                y0 = hi[1] if cy else lo[1]
                x0 = hi[2] if cx else lo[2]
                sign = -1.0 if (3 - cz - cy - cx) % 2 else 1.0
                total = total + sign * t[z0 : z0 + shape[0], y0 : y0 + shape[1], x0 : x0 + shape[2]]
    return total


def kuwahara(volume: np.ndarray, radius: int) -> np.ndarray:
    """3D Kuwahara (octant regions of side radius+1), vectorised."""
    r = int(radius)
    if r < 1:
        return np.asarray(volume, dtype=np.float32).copy()
    f = np.pad(np.asarray(volume, dtype=np.float64), r, mode="edge")
    s1, s2 = _summed(f), _summed(f * f)
    del f
    shape = volume.shape
    n = float((r + 1) ** 3)
    best_var = np.full(shape, np.inf)
    out = np.zeros(shape, dtype=np.float64)
    for octant in OCTANTS:
        # box of voxel i along one axis, in padded coordinates: [i + r - r*(1-s), i + r + r*s]
        lo = [r - r * (1 - s) for s in octant]
        hi = [lo_i + r + 1 for lo_i in lo]  # exclusive upper bound in the summed table

        mean = _box_sum(s1, lo, hi, shape) / n
        var = _box_sum(s2, lo, hi, shape) / n - mean * mean
        better = var < best_var
        best_var = np.where(better, var, best_var)
        out = np.where(better, mean, out)
    return out.astype(np.float32)


def kuwahara_reference(volume: np.ndarray, radius: int) -> np.ndarray:
    """Slow, obvious 3D Kuwahara (loops over voxels) for testing the vectorised one on small crops."""
    r = int(radius)
    f = np.pad(np.asarray(volume, dtype=np.float64), r, mode="edge")
    out = np.zeros(volume.shape, dtype=np.float64)
    for z in range(volume.shape[0]):
        for y in range(volume.shape[1]):
            for x in range(volume.shape[2]):
                best = (np.inf, 0.0)
                for octant in OCTANTS:
                    sl = tuple(
                        slice(c + r - r * (1 - s), c + r - r * (1 - s) + r + 1) for c, s in zip((z, y, x), octant)
                    )
                    region = f[sl]
                    var = region.var()
                    if var < best[0]:
                        best = (var, region.mean())
                out[z, y, x] = best[1]
    return out.astype(np.float32)


def apply(volume: np.ndarray, method: str, radius: float) -> np.ndarray:
    """The import's 3D filter by name (``ImportSettings.filter``): BOX / KUWAHARA with an integer
    radius (rounded), BILATERAL with spatial sigma ``radius`` voxels and range sigma 0.08."""
    if method == "BOX":
        return box(volume, max(1, int(round(radius))))
    if method == "KUWAHARA":
        return kuwahara(volume, max(1, int(round(radius))))
    if method == "BILATERAL":
        return bilateral(volume, float(radius), 0.08)
    raise ValueError(f"unknown 3D filter {method!r}")
