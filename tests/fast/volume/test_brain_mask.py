# SPDX-License-Identifier: GPL-3.0-or-later
"""The brain mask found from a whole-head T1 MRI: on the shared whole-head MRI it lies inside the head,
leaves the scalp out, holds the brain's middle and has a brain's volume; scans without a brain to find
(a skull-stripped brain, a CT, a ball, a box full of tissue) say why in one line; the label merges with
a label map's."""

from __future__ import annotations

import numpy as np
import pytest
from support.paths import shared

from npr_anatomy_addon.io.headers import itk
from npr_anatomy_addon.volume.brain_mask import LABEL, find_brain, with_brain


@pytest.fixture(scope="module")
def head():
    sitk = itk()
    image = sitk.ReadImage(shared("mri_head", "MR.nii.gz"))
    return image, sitk.GetArrayFromImage(image).astype(np.float32), find_brain(image)


def test_the_brain_of_the_whole_head_mri_has_a_brains_volume(head):
    _, _, found = head
    assert found.found and not found.problem, found.problem
    # an adult brain with the fluid in its sulci and ventricles: about 1100-1700 mL (this head is small)
    assert 850.0 < found.volume_ml < 1800.0, found.volume_ml


def _depth_in_head(image, values):
    """The depth below the head's surface (mm), the head being each axial slice's tissue with what it
    encloses (the skull's and the fluid's dark voxels are inside; the box's faces are no surface)."""
    sitk = itk()
    tissue = values > 0.1 * np.percentile(values, 99)
    head = np.stack(
        [sitk.GetArrayFromImage(sitk.BinaryFillhole(sitk.GetImageFromArray(s.astype(np.uint8)))) for s in tissue]
    ).astype(bool)
    img = sitk.GetImageFromArray(head.astype(np.uint8))
    img.SetSpacing(image.GetSpacing())
    dist = sitk.SignedMaurerDistanceMap(img, insideIsPositive=True, squaredDistance=False, useImageSpacing=True)
    return np.clip(sitk.GetArrayFromImage(dist), 0.0, None)


def test_the_mask_lies_inside_the_head_and_leaves_the_scalp_out(head):
    image, values, found = head
    depth = _depth_in_head(image, values)
    mask = found.mask
    assert not (mask & (depth == 0)).any(), "brain voxels outside the head"
    # the scalp and the skull are more than 5 mm thick: (almost) no brain voxel in the head's outer 5 mm
    shell = (depth > 0) & (depth < 5.0)
    assert (mask & shell).sum() < 1e-4 * mask.sum(), (mask & shell).sum()
    # and the scalp's own voxels (outer 3 mm, bright fat and skin) are out
    assert not (mask & (depth > 0) & (depth < 3.0)).any()


def test_the_mask_holds_the_middle_of_the_brain(head):
    image, values, found = head
    mask = found.mask
    z, y, x = np.array(mask.shape) // 2
    spacing = np.array(image.GetSpacing())[::-1]
    r = (15.0 / spacing).astype(int)  # a 3 cm cube about the head's middle: deep inside the brain
    centre = mask[z - r[0] : z + r[0], y - r[1] : y + r[1], x - r[2] : x + r[2]]
    assert centre.mean() > 0.95, centre.mean()
    # the central axial slice: most of the head's tissue there is brain
    k = mask.shape[0] // 2
    tissue = values[k] > np.percentile(values, 50)
    assert (mask[k] & tissue).sum() > 0.5 * tissue.sum()


def test_a_skull_stripped_brain_says_it_has_no_scalp():
    found = find_brain(itk().ReadImage(shared("mri_brain", "T2.nii.gz")))
    assert not found.found and found.problem
    assert "\n" not in found.problem


def test_a_ct_in_hounsfield_units_is_refused_in_one_line():
    found = find_brain(itk().ReadImage(shared("ct_abdomen", "example_ct.nii.gz")), calibrated_hu=True)
    assert not found.found and "CT" in found.problem


def test_a_ct_without_hounsfield_units_is_no_t1_brain():
    """The bundled CT head (scanner numbers): the skull around its brain is brighter than the brain."""
    found = find_brain(itk().ReadImage(shared("ct_head", "CThead.mha")))
    assert not found.found and "bright" in found.problem, found.problem


def _image(array, spacing=(1.0, 1.0, 1.0)):
    img = itk().GetImageFromArray(array.astype(np.float32))
    img.SetSpacing(spacing)
    return img


def test_a_small_ball_and_a_full_box_are_no_brain():
    n = 48
    z, y, x = np.indices((n, n, n), dtype=np.float32)
    r = np.sqrt((z - n / 2) ** 2 + (y - n / 2) ** 2 + (x - n / 2) ** 2)
    ball = find_brain(_image(np.where(r < 18, 300.0, 0.0) + np.where(r < 12, 200.0, 0.0)))
    assert not ball.found and "mL" in ball.problem, ball.problem
    rng = np.random.default_rng(1)
    full = find_brain(_image(200.0 + 50.0 * rng.random((96, 96, 96)), (2.0, 2.0, 2.0)))
    assert not full.found and full.problem, full.problem


def test_the_brain_label_joins_a_label_maps_labels():
    ids = np.zeros((4, 4, 4), np.int32)
    ids[0] = 3
    brain = np.zeros((4, 4, 4), bool)
    brain[:2] = True
    out, names = with_brain(ids, {3: "tumour"}, brain)
    assert names == {3: "tumour", 4: LABEL}
    assert (out[0] == 3).all() and (out[1] == 4).all() and (out[2:] == 0).all()  # the label map's own stay
    alone, names = with_brain(None, {}, brain)
    assert names == {1: LABEL} and alone.sum() == brain.sum()


def test_on_a_head_with_a_reference_mask_it_lies_within_the_brain_and_overlaps_it():
    """A 3T T1 MPRAGE with HD-BET's mask of the same head (shared ``mri_head_philips/``): the mask found lies
    within the reference (no scalp, skull or eyes) and overlaps it (Dice 0.81 measured: the reference also
    holds the fluid around the brain, and the mask misses the cortex's outer millimetres and, on this scan,
    the inferior temporal lobes, which 3T's fall-off leaves dark)."""
    sitk = itk()
    image = sitk.ReadImage(shared("mri_head_philips", "T1.nii.gz"))
    reference = sitk.ReadImage(shared("mri_head_philips", "brain_mask_hdbet.nii.gz"))
    moved = sitk.Resample(sitk.Cast(reference, sitk.sitkFloat32), image, sitk.Transform(), sitk.sitkLinear, 0.0)
    ref = sitk.GetArrayFromImage(moved) >= 0.5
    found = find_brain(image)
    assert found.found, found.problem
    both = np.count_nonzero(found.mask & ref)
    assert both > 0.98 * found.mask.sum(), both / found.mask.sum()
    assert 2.0 * both / (found.mask.sum() + ref.sum()) > 0.78
