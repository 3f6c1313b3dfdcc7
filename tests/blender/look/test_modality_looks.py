# SPDX-License-Identifier: GPL-3.0-or-later
"""The looks per kind of scan, each on a real scan of its kind: the intended structures are in the
focus and context levels where the anatomy has them (measured on the focus/context layers)."""

from __future__ import annotations

import os

import bpy
import numpy as np
import pytest
from support.paths import ROOT, SAMPLES, shared

from npr_anatomy_addon.core.errors import LookError
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look import brain_focus
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look.illustration import Illustration
from npr_anatomy_addon.outputs import exr_layers
from npr_anatomy_addon.render import engine as render
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume import pipeline

SIZE = 72


def _layers(tmp_path, look_file, scan, modality="AUTO", size=SIZE, edit=None, mask=True):
    loaded = config.load(os.path.join(ROOT, "sample_configs", look_file), need_scan=False)
    look = loaded.look
    look.render.quality = "DRAFT"
    if edit:
        edit(look)
    settings = (
        brain_focus.import_settings(look, ImportSettings(modality=modality))
        if mask
        else ImportSettings(modality=modality)
    )
    prepared = pipeline.prepare_volume(scan, settings, str(tmp_path / "c"))
    obj = scan_object.create_scan_object(prepared, bpy.context.scene.collection, look=look)
    ill = Illustration(scan, ImportSettings(modality=modality), look, loaded.camera)
    ill.output.size = [size, size]
    render.setup_illustration(bpy.context.scene, obj, ill)
    return exr_layers.render_layers(bpy.context.scene, obj)


def _centroid_row(alpha):
    rows = np.arange(alpha.shape[0])
    return float((alpha.sum(axis=1) * rows).sum() / alpha.sum())


def test_ct_abdomen_bones_in_focus_organs_as_context(fresh, tmp_path):
    layers = _layers(tmp_path, "ct_abdomen_bones.toml", shared("ct_abdomen", "example_ct.nii.gz"))
    focus, context = layers["focus"][..., 3], layers["context"][..., 3]
    # the spine runs down the middle of the front view: opaque bone in the central columns
    centre = focus[:, SIZE // 2 - 4 : SIZE // 2 + 4]
    rows = np.nonzero(layers["beauty"][..., 3].max(axis=1) > 0.5)[0]
    assert (centre[rows].max(axis=1) > 0.2).mean() > 0.6, (centre[rows].max(axis=1) > 0.2).mean()
    assert (focus > 0.5).mean() < 0.4  # bones, not the whole body
    assert (context > 0.05).mean() > 2 * (focus > 0.5).mean()  # the organs' haze around them


def test_industrial_tooth_enamel_crown_on_top(fresh, tmp_path):
    layers = _layers(tmp_path, "industrial_tooth.toml", shared("ct_tooth", "tooth.nhdr"))
    focus, context = layers["focus"][..., 3], layers["context"][..., 3]
    assert focus.sum() > 0 and context.sum() > 0
    assert _centroid_row(focus) < _centroid_row(context) - 8  # the enamel crown above the dentin roots


def test_mri_brain_gyri_focus_is_the_brain_with_contours(fresh, tmp_path):
    layers = _layers(tmp_path, "mri_brain_gyri.toml", shared("mri_brain", "T2.nii.gz"), "MRI_T2")
    beauty, focus = layers["beauty"], layers["focus"][..., 3]
    brain = beauty[..., 3] > 0.5
    assert brain.mean() > 0.2
    assert (focus[brain] > 0.5).mean() > 0.9  # the brain's pixels are the focus level's
    # contours: the outline of the brain darker than its inside (premultiplied colour over alpha)
    lum = beauty[..., :3].mean(axis=-1) / np.maximum(beauty[..., 3], 1e-3)
    inner = brain.copy()
    for axis in (0, 1):
        for shift in (-3, 3):
            inner &= np.roll(brain, shift, axis=axis)
    ring = brain & ~inner
    assert lum[ring].mean() < 0.85 * lum[inner].mean()


def _mm_inside(mask, mm_per_px):
    """Each pixel's distance to the outside of ``mask`` (mm)."""
    import SimpleITK as sitk

    img = sitk.GetImageFromArray(mask.astype(np.uint8))
    img.SetSpacing((mm_per_px, mm_per_px))
    return sitk.GetArrayFromImage(sitk.SignedMaurerDistanceMap(img, insideIsPositive=True, useImageSpacing=True))


@pytest.mark.parametrize("mask", [True, False])
def test_mri_head_brain_focus_is_the_brain_not_the_scalp(fresh, tmp_path, mask):
    """The whole-head T1 MRI from the left: the focus level (the brain mask's label; without the mask, the
    brain's class kept 12 mm below the skin) stays clear of the head's outline (the scalp, whose fat is as
    bright as the brain), covers a good part of the head, above its middle (the brain, not the face or
    neck). Without the ghosting, so that the context shows the whole head's outline."""
    size = 128

    def unghosted(look):
        look.labels.ghosting = 0.0

    layers = _layers(
        tmp_path, "mri_head_brain.toml", shared("mri_head", "MR.nii.gz"), "MRI_T1", size, unghosted, mask=mask
    )
    focus, context = layers["focus"][..., 3], layers["context"][..., 3]
    head = (focus > 0.02) | (context > 0.02)
    obj = next(o for o in bpy.data.objects if o.type == "VOLUME")
    meta = scan_object.scan_meta(obj)
    assert ("brain" in scan_object.scan_info(obj).label_names.values()) == mask
    lo, hi = meta["tissue_bounds"]
    cols = np.nonzero(head.any(axis=0))[0]
    mm_per_px = (hi[1] - lo[1]) / meta["scale"] / (cols[-1] - cols[0] + 1)  # seen from the left: A-P across
    inside = _mm_inside(head, mm_per_px)
    brain = focus > 0.5
    assert brain.mean() > 0.25 * head.mean(), (brain.mean(), head.mean())
    assert np.percentile(inside[brain], 2) > 6.0, np.percentile(inside[brain], 2)  # not the scalp
    rows = np.nonzero(head.any(axis=1))[0]  # above the face and neck: in the head's upper part
    assert _centroid_row(brain.astype(float)) < rows[0] + 0.6 * (rows[-1] - rows[0])


def test_mri_abdomen_organs_from_above(fresh, tmp_path):
    """The slab's face seen from above: the organs (focus) fill the body, its wall (context) rings it."""
    layers = _layers(tmp_path, "mri_abdomen_organs.toml", shared("mri_abdomen", "example_mr_sm.nii.gz"), "MRI_T1")
    body = layers["beauty"][..., 3] > 0.5
    assert body.mean() > 0.3  # the axial face, not a thin edge-on band
    assert (layers["focus"][..., 3][body] > 0.3).mean() > 0.5
    assert layers["context"][..., 3][body].mean() > 0.02


def _runs(mask):
    """(start, stop) of the runs of True in a 1-D mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]))


def test_cta_vessels_red_in_focus_bone_a_pale_ghost(fresh, tmp_path):
    """CT angiography phantom (no CTA among the shared scans): a contrast-filled vessel (350 HU, r 4 mm,
    the patient's right: the image's left) and a bone (1300 HU, r 6 mm) in soft tissue. Seen from the
    front the vessel is an opaque red band in the focus layer; the bone's band is paler; the soft tissue
    between them a faint context."""
    from support.phantom import write_cta_phantom

    size = 128
    layers = _layers(tmp_path, "cta_vessels.toml", write_cta_phantom(tmp_path / "cta.mha"), size=size)
    beauty, focus, context = layers["beauty"], layers["focus"], layers["context"]
    row = beauty[size // 2]
    runs = _runs(row[:, 3] > 0.5)
    assert len(runs) == 2, runs
    (v0, v1), (b0, b1) = runs
    assert 1.2 * (v1 - v0) < b1 - b0, "the vessel (r 4 mm) left of the wider bone (r 6 mm)"
    vessel, bone = row[(v0 + v1) // 2], row[(b0 + b1) // 2]
    assert vessel[3] > 0.8 and vessel[0] > 3 * vessel[1], vessel  # opaque red
    assert bone[0] / bone[1] < 0.6 * vessel[0] / vessel[1], (vessel, bone)  # paler
    assert focus[size // 2, (v0 + v1) // 2, 3] > 0.8, "the vessel is the focus level"
    between = (v1 + b0) // 2
    assert row[between, 3] < 0.3 and context[size // 2, between, 3] > focus[size // 2, between, 3]


def test_ct_head_skull_on_the_bundled_head(fresh, tmp_path):
    layers = _layers(tmp_path, "ct_head_skull.toml", os.path.join(SAMPLES, "ct_head_small", "headsq.mhd"), "CT")
    focus, context = layers["focus"][..., 3], layers["context"][..., 3]
    assert (focus > 0.5).mean() > 0.1 and context.max() > 0.05


@pytest.mark.parametrize("look_file", ["ct_abdomen_bones.toml", "ct_head_skull.toml"])
def test_a_ct_look_refuses_an_mri(fresh, tmp_path, look_file):
    look = config.load(os.path.join(ROOT, "sample_configs", look_file), need_scan=False).look
    prepared = pipeline.prepare_volume(
        shared("mri_brain", "T2.nii.gz"), ImportSettings(modality="MRI_T2"), str(tmp_path / "c")
    )
    with pytest.raises(LookError, match="the look is made for CT scans, this one is MRI_T2"):
        scan_object.create_scan_object(prepared, look=look)


def test_moving_the_minimum_depth_is_live(fresh, tmp_path):
    """12 -> 20 mm sets the depth gate's node values (no rebuild); 0 removes the gate, 12 brings it back."""
    from shader_nodes.label_levels import depth_name

    look = config.load(os.path.join(ROOT, "sample_configs", "mri_head_brain.toml"), need_scan=False).look
    look.brain_mask, look.level("brain").labels, look.level("brain").min_depth = False, "", 12.0  # a depth look
    prepared = pipeline.prepare_volume(
        shared("mri_head", "MR.nii.gz"), ImportSettings(modality="MRI_T1"), str(tmp_path / "c")
    )
    obj = scan_object.create_scan_object(prepared, bpy.context.scene.collection, look=look)
    nodes = obj.data.materials[0].node_tree.nodes
    gate = nodes[depth_name(0)]
    assert gate.inputs["From Min"].default_value == pytest.approx(10.5)
    look.level("brain").min_depth = 20.0
    scan_object.apply_look(obj, look.validate())
    assert nodes[depth_name(0)] == gate and gate.inputs["From Max"].default_value == pytest.approx(21.5)
    look.level("brain").min_depth = 0.0
    scan_object.apply_look(obj, look.validate())
    assert depth_name(0) not in obj.data.materials[0].node_tree.nodes
    look.level("brain").min_depth = 12.0
    scan_object.apply_look(obj, look.validate())
    assert depth_name(0) in obj.data.materials[0].node_tree.nodes
