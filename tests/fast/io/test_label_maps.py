# SPDX-License-Identifier: GPL-3.0-or-later
"""Label maps matched to their scan in patient space: the real 41-structure
segmentation of ct_abdomen, a shifted copy that lands shifted, a mismatched one refused naming both."""

from __future__ import annotations

import json

import numpy as np
import pytest
import SimpleITK as sitk
from support.paths import shared

from npr_anatomy_addon.core.errors import ScanError
from npr_anatomy_addon.io.label_maps import read_label_map, select, unknown

CT = shared("ct_abdomen", "example_ct.nii.gz")
SEG = shared("ct_abdomen", "example_seg.nii.gz")


@pytest.fixture(scope="module")
def scan():
    return sitk.ReadImage(CT)


def test_the_real_segmentation_with_its_names(scan):
    lm = read_label_map(SEG, scan, CT, names_path=shared("ct_abdomen", "example_seg_labels.json"))
    assert len(lm.ids) == 41 and lm.names[5] == "liver" and lm.resampled, "30 slices onto the scan's 112"
    arr = sitk.GetArrayViewFromImage(lm.image)
    assert arr.shape == sitk.GetArrayViewFromImage(scan).shape
    original = sitk.GetArrayFromImage(sitk.ReadImage(SEG))
    assert np.array_equal(arr[82:112], original), "the same voxels, over the scan's slices 82-111 (its header's origin)"
    assert not arr[:82].any(), "nothing invented"
    vertebrae = select(lm.names, "vertebrae_*")
    assert vertebrae and all(lm.names[i].startswith("vertebrae_") for i in vertebrae)
    assert select(lm.names, "liver | 1") == {5, 1} and unknown(lm.names, "liver | heart_x") == ["heart_x"]


def test_a_shifted_label_map_lands_shifted(scan, tmp_path):
    seg = sitk.ReadImage(SEG)
    moved = sitk.Image(seg)
    origin = list(seg.GetOrigin())
    origin[0] -= 30.0  # direction (-1, -1, 1): -30 mm in x is +10 voxels of index x
    moved.SetOrigin(origin)
    path = tmp_path / "moved.nii.gz"
    sitk.WriteImage(moved, str(path))
    lm = read_label_map(path, scan, CT)
    a = sitk.GetArrayViewFromImage(lm.image)[82:112]
    b = sitk.GetArrayViewFromImage(seg)
    assert np.array_equal(a[:, :, 10:], b[:, :, :-10]) and not a[:, :, :10].any()
    assert lm.names[5] == "label 5", "no names file beside it: numbered"
    (tmp_path / "moved_labels.json").write_text(json.dumps({"5": "liver"}))
    assert read_label_map(path, scan, CT).names[5] == "liver", "a names file beside it is found"


def test_a_label_map_of_another_place_is_refused_naming_both(scan, tmp_path):
    seg = sitk.ReadImage(SEG)
    far = sitk.Image(seg)
    far.SetOrigin((5000.0, 0.0, 0.0))
    path = tmp_path / "elsewhere.nii.gz"
    sitk.WriteImage(far, str(path))
    with pytest.raises(ScanError, match=r"elsewhere.nii.gz: does not overlap example_ct.nii.gz"):
        read_label_map(path, scan, CT)
    frac = sitk.Cast(seg, sitk.sitkFloat32) * 0.5
    sitk.WriteImage(frac, str(tmp_path / "fractional.nii.gz"))
    with pytest.raises(ScanError, match="fractional values"):
        read_label_map(tmp_path / "fractional.nii.gz", scan, CT)
