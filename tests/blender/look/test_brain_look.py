# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole-head MRI look with its brain mask: the command line's look file needs no extra option (the
look asks the import for the mask), the picture is legible (contrast and dark lines over the head, as
``bench/bench_brain_look.py`` measures at print size), the brain label joins a user's label map, and a
scan without a brain to find says so in one line and still renders, the look falling back to depth."""

from __future__ import annotations

import os

import numpy as np
import pytest
import SimpleITK as sitk
from PIL import Image
from support.paths import ROOT, shared

from bench.bench_brain_look import legibility
from npr_anatomy_addon import api
from npr_anatomy_addon.look.brain_focus import FALLBACK_DEPTH
from npr_anatomy_addon.look.placement import placed
from npr_anatomy_addon.scene import scan_object

LOOK = os.path.join(ROOT, "sample_configs", "mri_head_brain.toml")


@pytest.fixture(scope="module")
def head_render(tmp_path_factory):
    import bpy

    tmp = tmp_path_factory.mktemp("brain")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    ill = api.load_look(LOOK)
    ill.look.render.quality = "DRAFT"
    ill.output.size, ill.output.background = [128, 128], "TRANSPARENT"
    warnings: list = []
    obj = api.import_scan(
        shared("mri_head", "MR.nii.gz"), look=ill.look, cache_dir=str(tmp / "c"), warnings=warnings, validated=True
    )
    api.render(obj, str(tmp / "head.png"), ill)
    yield scan_object.scan_info(obj), warnings, np.asarray(Image.open(tmp / "head.png").convert("RGBA"))
    bpy.ops.wm.read_factory_settings(use_empty=True)


def test_the_look_file_alone_brings_the_brain_mask(head_render):
    info, warnings, _ = head_render
    assert list(info.label_names.values()) == ["brain"]
    assert info.meta["brain_mask"]["found"] and 800 < info.meta["brain_mask"]["volume_ml"] < 1800
    assert not [w for w in warnings if "brain" in w]


def test_the_brain_plate_is_legible(head_render):
    """128² DRAFT in Cycles: the brain's gyri and outlines give the plate contrast and dark lines (the look
    without the mask measured 0.08 and 0.72 at 192²)."""
    _, _, rgba = head_render
    std, p5 = legibility(rgba)
    assert std >= 0.12 and p5 <= 0.55, (std, p5)


def test_the_brain_label_joins_a_label_map(fresh, tmp_path):
    """A label map of one label (a box in the middle of the head) and the brain mask: both labels; the box
    keeps its own id where the two overlap."""
    scan = shared("mri_head", "MR.nii.gz")
    image = sitk.ReadImage(scan)
    ids = np.zeros(image.GetSize()[::-1], np.uint8)
    z, y, x = np.array(ids.shape) // 2
    ids[z - 5 : z + 5, y - 5 : y + 5, x - 5 : x + 5] = 7
    labels = sitk.GetImageFromArray(ids)
    labels.CopyInformation(image)
    sitk.WriteImage(labels, str(tmp_path / "box.nii.gz"))
    (tmp_path / "box_labels.json").write_text('{"7": "box"}')
    look = api.load_look(LOOK).look
    obj = api.import_scan(scan, labels=str(tmp_path / "box.nii.gz"), look=look, cache_dir=str(tmp_path / "c"))
    names = scan_object.scan_info(obj).label_names
    assert names == {7: "box", 8: "brain"}


def test_a_skull_stripped_brain_says_so_and_falls_back(fresh, tmp_path):
    """No brain mask on a brain without its head: one line says why, the look still applies (its brain
    level draws the brain's class below the surface instead)."""
    warnings: list = []
    obj = api.import_scan(
        shared("mri_brain", "T2.nii.gz"),
        look=api.load_look(LOOK).look,
        cache_dir=str(tmp_path / "c"),
        warnings=warnings,
    )
    lines = [w for w in warnings if "no brain mask" in w]
    assert len(lines) == 1 and "T2.nii.gz" in lines[0] and "\n" not in lines[0], warnings
    info = scan_object.scan_info(obj)
    assert not info.label_names and not info.meta["brain_mask"]["found"]
    drawn = placed(api.look_of(obj), info.meta).level("brain")  # what the material draws
    assert not drawn.labels and drawn.min_depth == FALLBACK_DEPTH
