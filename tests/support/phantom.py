# SPDX-License-Identifier: GPL-3.0-or-later
"""A synthetic CT phantom (HU) for style tests: a bone sphere (left) and a soft-tissue sphere (right)
side by side in air, with partial-volume boundaries like a real scanner's (Gaussian blur)."""

from __future__ import annotations

import numpy as np
import SimpleITK as sitk

SHAPE = (64, 64, 128)  # z, y, x voxels of 1 mm
RADIUS = 24.0
BONE_CENTRE = (32.0, 32.0, 33.0)  # z, y, x
SOFT_CENTRE = (32.0, 32.0, 95.0)


def write_phantom(path) -> str:
    z, y, x = np.indices(SHAPE, dtype=np.float32)
    vol = np.full(SHAPE, -1000.0, dtype=np.float32)
    for centre, hu in ((BONE_CENTRE, 1300.0), (SOFT_CENTRE, 40.0)):
        r = np.sqrt((z - centre[0]) ** 2 + (y - centre[1]) ** 2 + (x - centre[2]) ** 2)
        vol[r <= RADIUS] = hu
    img = sitk.GetImageFromArray(vol)
    img = sitk.SmoothingRecursiveGaussian(img, 1.0)
    img = sitk.Cast(sitk.Round(img), sitk.sitkInt16)
    img.SetSpacing((1.0, 1.0, 1.0))
    sitk.WriteImage(img, str(path))
    return str(path)


TWO_SPHERES = (((32.0, 32.0, 34.0), 24.0), ((32.0, 32.0, 100.0), 12.0))  # (z, y, x) centre, radius in mm


def write_two_spheres(path) -> str:
    """Two bone spheres of different radius (24 and 12 mm) in air: contours on curvatures 2x apart."""
    z, y, x = np.indices(SHAPE, dtype=np.float32)
    vol = np.full(SHAPE, -1000.0, dtype=np.float32)
    for centre, radius in TWO_SPHERES:
        vol[np.sqrt((z - centre[0]) ** 2 + (y - centre[1]) ** 2 + (x - centre[2]) ** 2) <= radius] = 1300.0
    img = sitk.Cast(sitk.Round(sitk.SmoothingRecursiveGaussian(sitk.GetImageFromArray(vol), 1.0)), sitk.sitkInt16)
    img.SetSpacing((1.0, 1.0, 1.0))
    sitk.WriteImage(img, str(path))
    return str(path)


CTA_VESSEL, CTA_BONE = (32.0, 40.0), (32.0, 88.0)  # (y, x) axes of two tubes along z, in mm


def write_cta_phantom(path) -> str:
    """CT angiography in HU: a soft-tissue slab (40 HU) holding a contrast-filled vessel (350 HU, radius
    4 mm) and a bone (1300 HU, radius 6 mm), two tubes along z side by side, in air."""
    z, y, x = np.indices(SHAPE, dtype=np.float32)
    vol = np.full(SHAPE, -1000.0, dtype=np.float32)
    vol[4:60, 12:52, 8:120] = 40.0
    for (cy, cx), radius, hu in ((CTA_VESSEL, 4.0, 350.0), (CTA_BONE, 6.0, 1300.0)):
        vol[(4 <= z) & (z < 60) & ((y - cy) ** 2 + (x - cx) ** 2 <= radius**2)] = hu
    img = sitk.Cast(sitk.Round(sitk.SmoothingRecursiveGaussian(sitk.GetImageFromArray(vol), 0.7)), sitk.sitkInt16)
    img.SetSpacing((1.0, 1.0, 1.0))
    sitk.WriteImage(img, str(path))
    return str(path)
