# SPDX-License-Identifier: GPL-3.0-or-later
"""The depth below the body's surface behind a level's minimum depth: millimetres through the scan's
spacing, enclosed air counted as inside, 0 in the air around the body."""

from __future__ import annotations

import numpy as np

from npr_anatomy_addon.volume.surface_depth import depth_below_surface


def _ball(n=40, radius=15.0, hollow=0.0):
    z, y, x = np.indices((n, n, n), dtype=np.float32)
    r = np.sqrt((z - n / 2) ** 2 + (y - n / 2) ** 2 + (x - n / 2) ** 2)
    d = np.where(r <= radius, 0.5, 0.0).astype(np.float32)
    d[r < hollow] = 0.0
    return d


def test_depth_is_the_distance_from_the_surface_in_millimetres():
    n, radius = 40, 15.0
    for spacing in ((1.0, 1.0, 1.0), (0.5, 0.5, 0.5)):
        depth = depth_below_surface(_ball(n, radius), spacing, 0.1)
        c = n // 2
        # within two voxels (the depth runs from the outermost tissue voxels' centres, on a voxel sphere)
        assert abs(depth[c, c, c] - radius * spacing[0]) < 2 * spacing[0], (spacing, depth[c, c, c])
        assert abs(depth[c, c, c + 10] - (radius - 10) * spacing[0]) < 2 * spacing[0]
        assert depth[0, 0, 0] == 0.0 and depth[c, c, c + int(radius) + 2] == 0.0  # the air around it


def test_enclosed_air_is_inside_the_body():
    """A ball with a closed air pocket in its middle (a sinus, bowel gas): the pocket is not a surface;
    its voxels and those around it are as deep as a solid ball's."""
    solid = depth_below_surface(_ball(), (1.0, 1.0, 1.0), 0.1)
    hollow = depth_below_surface(_ball(hollow=5.0), (1.0, 1.0, 1.0), 0.1)
    assert np.array_equal(solid, hollow)


def test_anisotropic_voxels_count_in_millimetres():
    """Slices 3 mm apart, pixels 1 mm: the depth along z is three times the voxel count."""
    d = np.zeros((20, 40, 40), np.float32)
    d[2:18, 2:38, 2:38] = 0.5  # a slab, thinnest along z (16 slices = 48 mm; 36 px = 36 mm)
    depth = depth_below_surface(d, (1.0, 1.0, 3.0), 0.1)
    assert abs(depth[10, 20, 20] - 18.0) < 2.0, depth[10, 20, 20]  # nearest surface: the sides, 18 mm
    assert depth[3, 20, 20] == 3.0 and depth[2, 20, 20] == 0.0  # one slice in from the bottom slice: 3 mm
