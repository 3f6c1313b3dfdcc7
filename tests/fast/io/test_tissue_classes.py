# SPDX-License-Identifier: GPL-3.0-or-later
"""Modality and tissue classes: the rules, without Blender."""

from __future__ import annotations

import numpy as np
import pytest
import SimpleITK as sitk

from npr_anatomy_addon.io import tissue_classes as tc
from npr_anatomy_addon.volume.normalise import IntensityMapping


def test_modality_from_setting_tag_or_units():
    assert tc.modality("MRI_T2", "CT", True) == "MRI_T2"  # the user's choice wins
    assert tc.modality("AUTO", "MR", False) == "MRI_T1"
    assert tc.modality("AUTO", "MR", False, "AX T2 FLAIR") == "MRI_T2"
    assert tc.modality("AUTO", "CT", False) == "CT"
    assert tc.modality("AUTO", "", True) == "CT"  # air at -1000: Hounsfield units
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
    assert got["density"][-1] == 1.0 and tc.classes_text(got, "HU").startswith("HU classes: air, fat")


CT = {
    "name": "abdomen",
    "mapping": {"low": -1024.0, "high": 1700.0, "unit": "HU"},
    "classes": tc.classes(None, True, 4, IntensityMapping("HU", -1024.0, 1700.0, "HU")),
}
MRI = {
    "name": "head",
    "mapping": {"low": 0.0, "high": 500.0, "unit": ""},
    "classes": {
        "method": "otsu",
        "names": ["class 1", "class 2", "class 3"],
        "bounds": [60.0, 200.0],
        "density": [0.12, 0.4],
    },
}


def test_placement_on_values_and_classes():
    assert tc.place("0.45", MRI, False) == 0.45
    assert tc.place("300 HU", CT, False) == pytest.approx((300 + 1024) / 2724)
    assert tc.place("250 units", MRI, False) == pytest.approx(0.5)
    assert tc.place("bone", CT, False) == pytest.approx((300 + 1024) / 2724)
    assert tc.place("class 2 of 3", MRI, False) == 0.12 and tc.place("class 2", MRI, True) == pytest.approx(0.26)
    assert tc.place("brightest", MRI, False) == 0.4 and tc.place("Brightest", MRI, True) == pytest.approx(0.7)
    assert tc.place("darkest", MRI, False) == 0.0
    assert tc.place("bone | class 3 of 3", CT, False) == tc.place("bone", CT, False)  # CT: the first fits
    assert tc.place("bone | class 3 of 3", MRI, False) == 0.4  # MRI: the second
    with pytest.raises(tc.PlacementError, match="is a CT class.*asks for 4 classes"):
        tc.place("bone | class 4 of 4", MRI, False)


@pytest.mark.parametrize(
    "spec, message",
    [
        ("300 HU", "is in Hounsfield units, but this scan is not"),
        ("class 4 of 4", "asks for 4 classes, but this scan has 3"),
        ("class 5", "this scan has classes 1 to 3"),
        ("bone", "is a CT class"),
        ("class three", "not a density, a value with its unit"),
        ("purple", "not a density"),
    ],
)
def test_placement_says_what_the_scan_lacks(spec, message):
    with pytest.raises(tc.PlacementError, match=message):
        tc.place(spec, MRI, False)


def test_a_placed_look_fits_each_scan_or_says_why():
    from npr_anatomy_addon.look.model import Look, LookError
    from npr_anatomy_addon.look.placement import placed

    look = Look.from_dict(
        {"levels": [{"name": "bone", "at": "brightest"}], "transfer_function": {"bone": {"at": "brightest"}}}
    )
    here = placed(look, MRI, "head.nii.gz")
    assert here.levels[0].min_density == 0.4 and here.transfer_function.bone.center == pytest.approx(0.7)
    assert look.levels[0].min_density == 0.46  # the look itself is unchanged
    assert placed(Look(), MRI) is not None
    ct_look = Look.from_dict({"levels": [{"name": "bone", "at": "bone"}]})
    assert placed(ct_look, CT).levels[0].min_density == pytest.approx((300 + 1024) / 2724)
    with pytest.raises(LookError, match=r"head.nii.gz: the look does not fit this scan: 'bone' is a CT class"):
        placed(ct_look, MRI, "head.nii.gz")


def test_a_look_for_one_modality_is_refused_on_another():
    from npr_anatomy_addon.look.model import Look, LookError
    from npr_anatomy_addon.look.placement import fits, placed

    assert fits("MRI", "MRI_T2") and fits("CT", "CTA") and fits("ANY", "OTHER") and not fits("CT", "MRI_T1")
    ct_look = Look.from_dict({"modality": "CT"})
    assert placed(ct_look, {**CT, "modality": "CT"}) is ct_look
    with pytest.raises(LookError, match="head: the look is made for CT scans, this one is MRI_T1"):
        placed(ct_look, {**MRI, "modality": "MRI_T1"}, "head")
