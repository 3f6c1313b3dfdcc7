# SPDX-License-Identifier: GPL-3.0-or-later
"""How deep below the body's surface each voxel lies, in millimetres.

For levels that keep only deep tissue (``LevelStyle.min_depth``): in a T1 head MRI the scalp's fat
and skin are as bright as the brain, so no transfer function separates them, but the scalp lies within
a centimetre of the surface and the brain deeper. The body is the voxels at or above the import's air
threshold with the air it encloses filled in (sinuses, bowel gas: inside the body; the airways that
open to the outside stay outside); the depth is SimpleITK's signed Maurer distance from its surface
(from the centres of its outermost voxels, so within about a voxel), in the scan's spacing, 0 outside
the body. A derived field like the label memberships
(``label_grids``): computed once per scan when a look first needs it.
"""

from __future__ import annotations

import numpy as np

from ..io.headers import itk

MAX_DEPTH = 300.0  # mm: deeper is stored as this (no body is thicker than 60 cm)


def depth_below_surface(density: np.ndarray, spacing: tuple, air_threshold: float) -> np.ndarray:
    """[z, y, x] float32: each voxel's depth below the body's surface in mm (0 in the air around it);
    ``density`` [z, y, x] in the import's scale, ``spacing`` (x, y, z) mm."""
    sitk = itk()
    body = sitk.GetImageFromArray((density >= np.float32(air_threshold)).astype(np.uint8))
    body.SetSpacing(tuple(float(s) for s in spacing))
    body = sitk.BinaryFillhole(body, fullyConnected=False, foregroundValue=1)
    dist = sitk.SignedMaurerDistanceMap(body, insideIsPositive=True, squaredDistance=False, useImageSpacing=True)
    del body
    out = sitk.GetArrayFromImage(dist).astype(np.float32, copy=False)
    return np.clip(out, 0.0, MAX_DEPTH, out=out)
