# SPDX-License-Identifier: GPL-3.0-or-later
"""The curvature of the density's isosurfaces, for contours of a chosen width (Kindlmann et al. 2003,
"Curvature-based transfer functions for direct volume rendering").

Per voxel, the geometry tensor G = -P H P / |g| (g the gradient, H the Hessian of the smoothed density,
P = I - n n^T the projection onto the isosurface's tangent plane, n = -g/|g| the outward normal): for
any tangent direction t, t^T G t is the surface's normal curvature along t (1/r on a sphere of radius r
drawn bright on dark). The shader needs the curvature along the view direction v projected onto the
tangent plane, kappa_v = v^T G v / (1 - (n.v)^2), and draws a contour where |n.v| <= sqrt(T kappa_v (2 -
T kappa_v)), T the line's width in object units: lines of that width whatever the surface's curvature.

G is symmetric: six numbers, ``COMPONENTS``, in object space (1 / object units), so the grids work for
any scan direction and scale. SimpleITK smooths (the same sigma as the import's normals); the
derivatives are numpy central differences on the smoothed field, a slab of slices at a time (an
ITK Hessian filter would hold six full-size float64 images at once). Voxels where the gradient is
weak (homogeneous tissue, air) are 0, which keeps the grids sparse and the contours off there.
"""

from __future__ import annotations

import numpy as np

from ..io.headers import itk

COMPONENTS = ("xx", "yy", "zz", "xy", "xz", "yz")
MIN_GRADIENT = 0.02  # of the density per voxel: weaker gradients have no meaningful isosurface
# Voxels of smoothing, at least: central differences across a sharp edge overestimate the curvature
# (measured on spheres of 10 and 20 voxels: +24% at 1 voxel, +10% at 1.5, +5% at 2), by the same factor
# at every radius, so lines keep one width; 1.5 keeps small structures.
MIN_SIGMA = 1.5
_SLAB = 16


def needed(look) -> bool:
    """Whether a look draws contours of a width in pixels (and so reads the curvature grids)."""
    return any(lv.contours.enabled and lv.contours.width_mode == "PIXELS" for lv in look.levels)


def index_jacobian(transform, flip: bool) -> np.ndarray:
    """3x3: object-space step per numpy index step (columns: axes z, y, x of a [z, y, x] array) of a
    grid written by ``vdb.array_grid``."""
    o = np.array(transform.indexToWorld((0, 0, 0)))
    cols = [np.array(transform.indexToWorld(e)) - o for e in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
    if flip:  # the grid's first index runs -z (vdb.needs_flip)
        cols[0] = -cols[0]
    return np.stack(cols, axis=1)


def tensor(density: np.ndarray, jacobian: np.ndarray, sigma_voxels: float) -> np.ndarray:
    """[z, y, x, 6] float32: G's components (``COMPONENTS``, object space) of a [z, y, x] density."""
    sitk = itk()
    img = sitk.GetImageFromArray(density.astype(np.float32, copy=False))
    smooth = sitk.GetArrayFromImage(sitk.SmoothingRecursiveGaussian(img, max(float(sigma_voxels), 0.5)))
    del img
    inv = np.linalg.inv(jacobian)  # index step per object step: d/dobj = inv^T d/didx
    out = np.zeros(density.shape + (6,), np.float32)
    n = density.shape[0]
    # object units per voxel step: |g| x step is the density's change per voxel
    step = float(np.mean(np.linalg.norm(jacobian, axis=0)))
    for z0 in range(0, n, _SLAB):
        z1 = min(n, z0 + _SLAB)
        a, b = max(0, z0 - 2), min(n, z1 + 2)
        f = smooth[a:b].astype(np.float64)
        g_idx = np.stack(np.gradient(f) if f.shape[0] > 1 else _flat_gradient(f), axis=-1)
        h_idx = np.stack(
            [
                np.stack(np.gradient(g_idx[..., i]) if f.shape[0] > 1 else _flat_gradient(g_idx[..., i]), axis=-1)
                for i in range(3)
            ],
            axis=-2,
        )
        sl = slice(z0 - a, z0 - a + (z1 - z0))
        g_idx, h_idx = g_idx[sl], h_idx[sl]
        g = g_idx @ inv  # row vectors: g_obj = inv^T g_idx
        h = np.einsum("ji,...jk,kl->...il", inv, 0.5 * (h_idx + np.swapaxes(h_idx, -1, -2)), inv)
        mag = np.linalg.norm(g, axis=-1)
        ok = mag * step > MIN_GRADIENT
        nrm = np.zeros_like(g)
        nrm[ok] = -g[ok] / mag[ok, None]
        p = np.eye(3) - nrm[..., :, None] * nrm[..., None, :]
        geo = np.zeros_like(h)
        geo[ok] = -(p[ok] @ h[ok] @ p[ok]) / mag[ok, None, None]
        out[z0:z1] = np.stack([geo[..., i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))], axis=-1)
    return out


def _flat_gradient(f: np.ndarray) -> list:
    """np.gradient of a one-slice slab: no change along z."""
    gy, gx = np.gradient(f[0])
    return [np.zeros_like(f), gy[None], gx[None]]
