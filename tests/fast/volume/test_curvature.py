# SPDX-License-Identifier: GPL-3.0-or-later
"""The curvature tensor behind width-controlled contours: 1/r on spheres, in object units, for any
voxel size and grid direction; nothing in air."""

from __future__ import annotations

import numpy as np
import pytest

from npr_anatomy_addon.volume import curvature


def _sphere(n=48, radius=14.0):
    z, y, x = np.indices((n, n, n), dtype=np.float32)
    r = np.sqrt((z - n / 2) ** 2 + (y - n / 2) ** 2 + (x - n / 2) ** 2)
    return np.clip(radius + 0.5 - r, 0.0, 1.0).astype(np.float32)


def _principal(t, at):
    g = t[at]
    m = np.array([[g[0], g[3], g[4]], [g[3], g[1], g[5]], [g[4], g[5], g[2]]])
    return np.linalg.eigvalsh(m)


@pytest.mark.parametrize(
    "jacobian",
    [np.eye(3) * 0.5, np.diag([2.0, 0.5, 0.5]), 0.8 * np.array([[0.0, 0.6, 0.8], [1.0, 0.0, 0.0], [0.0, 0.8, -0.6]])],
)
def test_sphere_curvature_is_one_over_its_radius_in_object_units(jacobian):
    """Sampled on the sphere's surface in three directions: two principal curvatures 1/r (r in object
    units, through the grid's own voxel steps, scaled and oblique), the third (along the normal) 0."""
    n, radius = 48, 14.0
    t = curvature.tensor(_sphere(n, radius), jacobian, curvature.MIN_SIGMA)
    c = n // 2
    for at in ((c, c, c + 14), (c, c + 14, c), (c - 14, c, c)):
        step = np.linalg.norm(jacobian @ (np.array(at) - c))  # the surface point's distance, object units
        lo, mid, hi = _principal(t, at)
        if np.allclose(np.abs(np.linalg.svd(jacobian)[1]), np.abs(np.linalg.svd(jacobian)[1])[0]):
            assert abs(lo) < 0.05 / step
            assert mid == pytest.approx(1 / step, rel=0.15) and hi == pytest.approx(1 / step, rel=0.15)
        else:  # a stretched grid makes an ellipsoid: curvatures positive, none of the sphere's
            assert mid > 0 and hi > 0
    assert not t[0, 0, 0].any() and not t[c, c, c].any(), "no isosurface in air or inside homogeneous tissue"
