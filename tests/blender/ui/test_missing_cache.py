# SPDX-License-Identifier: GPL-3.0-or-later
"""A .blend moved without its cache folder, and a cache deleted under a saved .blend: a clear message
on load, in the panel and on render, and a re-import that works (automatic in background mode when the
scan is still there; the panel's Re-import Missing Grids otherwise)."""

from __future__ import annotations

import shutil

import bpy
import numpy as np
import pytest
from support import layout_check
from support.paths import copy_sample

from npr_anatomy_addon.core.errors import CacheError
from npr_anatomy_addon.render import engine as render
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.ui import panels, props


def _saved_scene(tmp_path):
    """A saved .blend in tmp/a with the small head imported through the panel (cache beside it)."""
    src = copy_sample(tmp_path)
    folder = tmp_path / "a"
    folder.mkdir()
    bpy.ops.wm.save_as_mainfile(filepath=str(folder / "scene.blend"))
    assert bpy.ops.npr_anatomy.import_scan(filepath=str(src / "headsq.mhd"), orientation="LPI") == {"FINISHED"}
    obj = bpy.context.active_object
    obj.npr_anatomy.look.levels[0].shading = "HATCHING"
    assert (folder / "npr_anatomy_cache").is_dir()
    bpy.ops.wm.save_mainfile()
    return src, folder


def _alpha(obj, tmp_path, name):
    sc = bpy.context.scene
    sc.render.resolution_x = sc.render.resolution_y = 32
    render.configure_render(sc, obj, "DRAFT")
    from npr_anatomy_addon.scene import camera

    camera.frame_camera(sc, obj)
    out = str(tmp_path / f"{name}.png")
    render.render_to_file(sc, out)
    img = bpy.data.images.load(out)
    return float(np.array(img.pixels[:])[3::4].max())


def test_blend_moved_without_its_cache_reimports_in_background(addon, tmp_path, capfd):
    src, folder = _saved_scene(tmp_path)
    moved = tmp_path / "b"
    moved.mkdir()
    shutil.copy(folder / "scene.blend", moved / "scene.blend")  # the cache stays behind in a/
    shutil.rmtree(folder)
    capfd.readouterr()
    bpy.ops.wm.open_mainfile(filepath=str(moved / "scene.blend"))
    err = capfd.readouterr().err
    assert "grid file" in err and "is missing" in err and "re-importing it now" in err, err
    obj = bpy.data.objects["headsq"]
    assert scan_object.missing_grid(obj) == ""
    assert (moved / "npr_anatomy_cache").is_dir()
    assert obj.npr_anatomy.look.levels[0].shading == "HATCHING", "the look is kept"
    assert _alpha(obj, tmp_path, "moved") > 0.5, "it renders the scan, not empty space"


def test_cache_deleted_under_a_saved_blend(addon, tmp_path, capfd):
    src, folder = _saved_scene(tmp_path)
    obj = bpy.context.active_object
    shutil.rmtree(folder / "npr_anatomy_cache")
    # the panel says so and offers the re-import
    text = scan_object.missing_grid_text(obj)
    assert "headsq" in text and "is missing" in text and "Re-import Missing Grids" in text
    drawn = layout_check.draw(panels.NPR_ANATOMY_PT_main, bpy.context)
    assert "npr_anatomy.restore_grids" in drawn.operators_drawn()
    # rendering is refused in words, not an empty picture
    with pytest.raises(CacheError, match="is missing"):
        render.setup_illustration(bpy.context.scene, obj, props.read_illustration(obj))
    with pytest.raises(RuntimeError, match="is missing"):
        bpy.ops.npr_anatomy.render_illustration()
    assert bpy.ops.npr_anatomy.restore_grids() == {"FINISHED"}
    obj = bpy.data.objects["headsq"]
    assert scan_object.missing_grid(obj) == "" and obj.npr_anatomy.look.levels[0].shading == "HATCHING"
    assert "Traceback" not in capfd.readouterr().err


def test_cache_and_scan_both_gone(addon, tmp_path, capfd):
    src, folder = _saved_scene(tmp_path)
    shutil.rmtree(folder / "npr_anatomy_cache")
    shutil.rmtree(src)
    capfd.readouterr()
    bpy.ops.wm.open_mainfile(filepath=str(folder / "scene.blend"))
    err = capfd.readouterr().err
    assert "is missing" in err and "not there either" in err, err
    obj = bpy.data.objects["headsq"]
    with pytest.raises(RuntimeError, match="import the scan again"):
        bpy.ops.npr_anatomy.render_illustration()
    with pytest.raises(RuntimeError, match="not there either"):
        bpy.ops.npr_anatomy.restore_grids()
    assert scan_object.missing_grid(obj)
