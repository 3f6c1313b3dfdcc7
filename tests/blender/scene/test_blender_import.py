# SPDX-License-Identifier: GPL-3.0-or-later
"""In Blender: operators, the volume object, its material, camera, renders, save/reload, unregister."""

from __future__ import annotations

import os

import bpy
import numpy as np
import pytest
from support.paths import HEAD, HEAD_SMALL, tree_digest

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume.pipeline import prepare_volume
from shader_nodes.handle import NprMaterial


def _render(scene, path, size=96):
    scene.render.resolution_x = scene.render.resolution_y = size
    render_mod.render_to_file(scene, str(path))
    img = bpy.data.images.load(str(path))
    px = np.array(img.pixels[:], dtype=np.float32).reshape(size, size, 4)
    bpy.data.images.remove(img)
    return px


def test_add_sample_makes_a_ready_to_render_scan(addon, tmp_path):
    assert bpy.ops.npr_anatomy.add_sample(sample="CT_HEAD_SMALL") == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.type == "VOLUME" and obj.name == "headsq"
    names = {g.name for g in obj.data.grids}
    assert {"density", "normal"} <= names
    meta = scan_object.scan_meta(obj)
    assert meta["size"] == [64, 64, 93] and meta["mapping"]["mode"] == "PERCENTILE"
    mat = obj.data.materials[0]
    assert NprMaterial(mat).transfer_function.elements[0].position == 0.0
    sc = bpy.context.scene
    assert sc.camera is not None and sc.cycles.volume_biased
    assert sc.view_settings.view_transform == "Standard" and sc.render.film_transparent
    assert obj.data.render.step_size == pytest.approx(0.0015)

    px = _render(sc, tmp_path / "head.png")
    alpha = px[..., 3]
    assert alpha[40:56, 40:56].mean() > 0.9, "the head is opaque in the middle of the frame"
    assert alpha[:6, :6].max() < 0.02 and alpha[-6:, -6:].max() < 0.02, "background is transparent"
    covered = alpha > 0.5
    # 0.150 before the scan's box ended at its outermost voxel centres (half a voxel less on every face)
    assert 0.12 < covered.mean() < 0.8, "the camera frames the scan"
    rgb = px[..., :3][covered]
    assert rgb.mean() > 0.5 and (rgb[:, 0] >= rgb[:, 2]).mean() > 0.9, "warm skin/bone colours"


def test_blender_sees_anisotropic_voxels_with_real_size(addon):
    prepared = prepare_volume(HEAD, ImportSettings(orientation="LPI"))
    obj = scan_object.create_scan_object(prepared)
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(dg)
    corners = np.array([tuple(c) for c in ev.bound_box])
    extent = corners.max(axis=0) - corners.min(axis=0)
    # Blender's own bounds of the active voxels: the head is taller than a 1:1:1 reading would say
    assert extent[2] > 0.2, extent
    lo, hi = np.array(prepared.meta["bounds"])
    leaf = 8 * np.array([0.001, 0.001, 0.002])  # Blender's bounds are whole 8^3-voxel leaves
    assert np.all(corners.min(axis=0) >= lo - leaf) and np.all(corners.max(axis=0) <= hi + leaf)
    assert extent[2] >= 0.226 - 0.004


def test_look_does_not_change_with_blender_scale(fresh, tmp_path):
    """Extinction per millimetre + step size per voxel: 10x the scale renders the same image."""
    images = []
    for scale in (0.001, 0.01):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        sc = bpy.context.scene
        obj = scan_object.create_scan_object(prepare_volume(HEAD_SMALL, ImportSettings(scale=scale, orientation="LPI")))
        sc.render.resolution_x = sc.render.resolution_y = 96
        render_mod.configure_render(sc, obj, "FINAL")  # less noise than DRAFT: the comparison is of looks
        cam = camera_mod.frame_camera(sc, obj, "LEFT")
        assert obj.data.render.step_size == pytest.approx(1.5 * scale)
        assert cam.data.clip_end > (cam.location - obj.location).length
        images.append(_render(sc, tmp_path / f"s{scale}.png"))
    diff = np.abs(images[0] - images[1])
    assert diff.mean() < 0.01 and np.percentile(diff, 99) < 0.1


def test_transfer_function_edits_node_values_only(fresh):
    obj = scan_object.create_scan_object(prepare_volume(HEAD_SMALL, ImportSettings()))
    mat = obj.data.materials[0]
    nodes_before = [n.name for n in mat.node_tree.nodes]
    look = Look()
    look.transfer_function.bone.opacity = 0.3
    look.transfer_function.opacity_scale = 4.0
    look.transfer_function.extra_points = [{"density": 0.6, "color": (1, 0, 0), "opacity": 0.5}]
    scan_object.apply_look(obj, look)
    assert [n.name for n in mat.node_tree.nodes] == nodes_before
    ramp = NprMaterial(mat).transfer_function
    positions = [e.position for e in ramp.elements]
    assert positions == sorted(positions) and len(positions) == len(look.transfer_function.points())
    red = [e for e in ramp.elements if abs(e.position - 0.6) < 1e-6]
    assert red and tuple(red[0].color)[:3] == (1.0, 0.0, 0.0)
    assert NprMaterial(mat).opacity_scale.default_value == pytest.approx(4000.0)


@pytest.mark.parametrize("scan", ["nifti", "dicom", "identity"])
def test_every_orientation_renders(fresh, tmp_path, scan):
    """Grids whose numpy-order transform would be mirrored (identity/RAS directions) still render."""
    import SimpleITK as sitk
    from support.paths import shared

    if scan == "nifti":
        path = shared("ct_abdomen", "example_ct.nii.gz")
    elif scan == "dicom":
        path = shared("ct_abdomen", "dicom_slab")
    else:
        path = str(tmp_path / "identity.mha")
        sitk.WriteImage(sitk.ReadImage(HEAD_SMALL), path)  # identity direction, no override
    obj = scan_object.create_scan_object(prepare_volume(path, ImportSettings()))
    sc = bpy.context.scene
    sc.render.resolution_x = sc.render.resolution_y = 64
    render_mod.configure_render(sc, obj, "DRAFT")
    camera_mod.frame_camera(sc, obj, "ANTERIOR")
    px = _render(sc, tmp_path / "o.png", 64)
    assert px[..., 3].max() > 0.9 and px[..., 3].mean() > 0.02, "the scan must be visible"


def test_saved_blend_references_cache_relatively_and_reloads(addon, tmp_path):
    project = tmp_path / "project"
    project.mkdir()
    blend = project / "plate.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL, orientation="LPI") == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.data.filepath.startswith("//npr_anatomy_cache"), obj.data.filepath
    assert os.path.isdir(project / "npr_anatomy_cache")
    bpy.ops.wm.save_mainfile()
    cached = tree_digest(project / "npr_anatomy_cache")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    obj = bpy.data.objects["headsq"]
    assert obj.data.grids.load(), obj.data.grids.error_message
    assert scan_object.scan_meta(obj)["size"] == [64, 64, 93]
    # re-importing the same scan with the same settings reuses the cache: nothing is rewritten
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL, orientation="LPI") == {"FINISHED"}
    assert tree_digest(project / "npr_anatomy_cache") == cached


def test_import_dicom_folder_and_nifti_with_operator(addon):
    from support.paths import shared

    assert bpy.ops.npr_anatomy.import_scan(filepath=shared("ct_abdomen", "dicom_slab")) == {"FINISHED"}
    assert scan_object.scan_meta(bpy.context.active_object)["mapping"]["unit"] == "HU"
    folder = shared("ct_abdomen")
    files = [{"name": "example_ct.nii.gz"}]
    assert bpy.ops.npr_anatomy.import_scan(directory=folder, files=files) == {"FINISHED"}
    assert bpy.context.active_object.name == "example_ct"


def test_operator_settings_match_import_settings(addon):
    """The operator exposes every ImportSettings field under the same name (one description)."""
    import dataclasses

    props = bpy.ops.npr_anatomy.import_scan.get_rna_type().properties.keys()
    for f in dataclasses.fields(ImportSettings):
        if f.name != "series_id":
            assert f.name in props, f.name
    defaults = ImportSettings()
    rna = bpy.ops.npr_anatomy.import_scan.get_rna_type().properties
    for name in ("scale", "hu_low", "hu_high", "percentile_low", "percentile_high", "air_threshold", "smoothing"):
        assert rna[name].default == pytest.approx(getattr(defaults, name)), name


def test_file_handler_accepts_scan_files(addon):
    from npr_anatomy_addon.ui.import_ops import NPR_ANATOMY_FH_scan

    exts = NPR_ANATOMY_FH_scan.bl_file_extensions.split(";")
    assert {".mhd", ".mha", ".nrrd", ".nhdr", ".nii", ".nii.gz", ".dcm"} <= set(exts)
    assert NPR_ANATOMY_FH_scan.bl_import_operator == "npr_anatomy.import_scan"
    assert "NPR_ANATOMY_FH_scan" in dir(bpy.types)


def test_unregister_leaves_nothing_behind(fresh):
    import npr_anatomy_addon

    def menu_funcs(menu):
        return list(getattr(menu.draw, "_draw_funcs", []))

    before_import = menu_funcs(bpy.types.TOPBAR_MT_file_import)
    before_add = menu_funcs(bpy.types.VIEW3D_MT_add)
    handlers = {
        k: len(getattr(bpy.app.handlers, k))
        for k in dir(bpy.app.handlers)
        if isinstance(getattr(bpy.app.handlers, k), list)
    }
    npr_anatomy_addon.register()
    assert hasattr(bpy.types, "NPR_ANATOMY_OT_import_scan")
    npr_anatomy_addon.unregister()
    for name in (
        "NPR_ANATOMY_OT_import_scan",
        "NPR_ANATOMY_OT_add_sample",
        "NPR_ANATOMY_FH_scan",
        "NPR_ANATOMY_MT_add_sample",
        "NPR_ANATOMY_AddonPreferences",
    ):
        assert not hasattr(bpy.types, name), name
    assert menu_funcs(bpy.types.TOPBAR_MT_file_import) == before_import
    assert menu_funcs(bpy.types.VIEW3D_MT_add) == before_add
    assert {k: len(getattr(bpy.app.handlers, k)) for k in handlers} == handlers
    # and it registers again cleanly (add-on reload)
    npr_anatomy_addon.register()
    npr_anatomy_addon.unregister()


def test_demo_command_renders_png(tmp_path):
    import subprocess
    import sys

    from support.paths import ROOT

    out = tmp_path / "demo.png"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "npr_anatomy_addon",
            "demo",
            "--sample",
            "CT_HEAD_SMALL",
            "--size",
            "64",
            "--quality",
            "DRAFT",
            "--output",
            str(out),
            "--cache-dir",
            str(tmp_path / "c"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    from PIL import Image

    im = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert im.shape == (64, 128, 3) and tuple(im[0, 0]) == (255, 255, 255)  # front and left, on white
    for half in (im[:, :64], im[:, 64:]):
        assert (half.min(axis=2) < 200).sum() > 200, "a skull in each view, not an empty frame"
    bad = subprocess.run(
        [sys.executable, "-m", "npr_anatomy_addon", "import", str(tmp_path / "nope.mha")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 1 and "nope.mha: file not found" in bad.stderr
