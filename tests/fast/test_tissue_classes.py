# SPDX-License-Identifier: GPL-3.0-or-later
"""Modality and tissue classes: the rules, without Blender."""

from __future__ import annotations

import numpy as np
import SimpleITK as sitk

from npr_anatomy_addon import tissue_classes as tc
from npr_anatomy_addon.volume import IntensityMapping


def test_modality_from_setting_tag_or_units():
    assert tc.modality("MRI_T2", "CT", True) == "MRI_T2"           # the user's choice wins
    assert tc.modality("AUTO", "MR", False) == "MRI_T1"
    assert tc.modality("AUTO", "MR", False, "AX T2 FLAIR") == "MRI_T2"
    assert tc.modality("AUTO", "CT", False) == "CT"
    assert tc.modality("AUTO", "", True) == "CT"                  # air at -1000: Hounsfield units
    assert tc.modality("AUTO", "", False) == "OTHER"


def test_histogram_classes_find_the_scan_s_own_tissues():
    """Three tissues at 100, 400 and 900 (noisy) in background 0: Otsu puts a bound between each."""
    rng = np.random.default_rng(0)
    arr = np.zeros((40, 40, 40), np.float32)
    arr[5:35, 5:35, 5:35] = 100
    arr[10:30, 10:30, 10:30] = 400
    arr[15:25, 15:25, 15:25] = 900
    arr += rng.normal(0, 20, arr.shape).astype(np.float32)
    img = sitk.GetImageFromArray(arr)
    got = tc.classes(img, False, 4, IntensityMapping("PERCENTILE", 0.0, 1000.0, ""))
    assert got["method"] == "otsu" and got["names"] == ["class 1", "class 2", "class 3", "class 4"]
    lo, mid, hi = got["bounds"]
    assert 0 < lo < 100 < mid < 400 < hi < 900
    assert np.allclose(got["density"], [b / 1000.0 for b in got["bounds"]])


def test_hounsfield_classes_are_physical():
    got = tc.classes(None, True, 4, IntensityMapping("HU", -1024.0, 1700.0, "HU"))
    assert got["names"] == ["air", "fat", "soft tissue", "contrast", "bone", "metal"]
    assert got["bounds"] == [-200.0, -30.0, 150.0, 300.0, 2500.0]
    assert got["density"][-1] == 1.0 and tc.describe(got, "HU").startswith("HU classes: air, fat")
