# SPDX-License-Identifier: GPL-3.0-or-later
"""The viewport is the render: after an import the scene holds the live engine's settings (the DRAFT
preset), the viewport's samples equal the render's; the panel's Live engine switch (saved in the .blend)
sets the scene for EEVEE or Cycles; Render Illustration renders with the look's own engine and quality
and puts the live settings back. Read headless as the scene's settings, before, during and after."""

from __future__ import annotations

import os

import bpy
from support import layout_check
from support.paths import ROOT

from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.render import eevee, live
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.ui import panels

DRAFT = render_mod.QUALITY["DRAFT"]


def test_an_import_sets_the_scene_for_live_work_in_eevee(panel_scan):
    sc = bpy.context.scene
    s = live.settings(sc)
    assert s["engine"] == "BLENDER_EEVEE"
    assert s["taa_viewport"] == s["taa_render"] == DRAFT["eevee_taa"]
    # DRAFT's grid (1 px, 192 slices) at the 1920x1080 default resolution, within the live budget:
    # 128 slices, 2 px froxels
    assert DRAFT["eevee_slices"] > s["slices"] == eevee.LIVE_SLICES
    assert s["tile"] == "2" and sc.render.resolution_x == 1920
    assert eevee.froxels(sc) <= eevee.FROXEL_BUDGET < eevee.froxels(sc) * 4
    assert not sc.eevee.use_volume_custom_range  # EEVEE fits the slices to the scan's box


def test_a_render_fits_the_slices_to_the_scan_as_its_camera_sees_it_then_live_work_has_eevees_own(panel_scan):
    sc = bpy.context.scene
    camera_mod.frame_camera(sc, panel_scan, "LEFT")  # just moved: its world matrix not yet updated
    lo, hi = camera_mod.world_bounds(panel_scan, "tissue_bounds")
    centre = (sc.camera.location - (lo + hi) / 2).length
    e = sc.eevee
    with eevee.fitted_range(sc):
        assert e.use_volume_custom_range
        assert sc.camera.data.clip_start <= e.volumetric_start < centre < e.volumetric_end <= sc.camera.data.clip_end
        # the tissue's depth (a box's corners along the view axis), far less than the camera's clip range
        assert e.volumetric_end - e.volumetric_start < 0.8 * (sc.camera.data.clip_end - sc.camera.data.clip_start)
    assert not e.use_volume_custom_range, "the viewport keeps EEVEE's own range"


def test_the_switch_sets_cycles_with_the_viewport_as_the_render(panel_scan):
    sc = bpy.context.scene
    sc.npr_anatomy_live_engine = "CYCLES"
    c = sc.cycles
    assert sc.render.engine == "CYCLES"
    assert c.preview_samples == c.samples == DRAFT["samples"]
    assert c.volume_preview_step_rate == c.volume_step_rate == DRAFT["step"]
    assert c.use_preview_denoising == c.use_denoising
    sc.npr_anatomy_live_engine = "EEVEE"
    assert sc.render.engine == "BLENDER_EEVEE"


def test_the_switch_is_saved_in_the_blend(panel_scan, tmp_path):
    bpy.context.scene.npr_anatomy_live_engine = "CYCLES"
    path = str(tmp_path / "live.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    assert bpy.context.scene.npr_anatomy_live_engine == "CYCLES"
    assert bpy.context.scene.render.engine == "CYCLES"


def test_render_illustration_uses_the_looks_engine_and_quality_then_goes_back_to_live(panel_scan, tmp_path):
    sc, p = bpy.context.scene, panel_scan.npr_anatomy
    p.output.size = (48, 48)
    p.output_path = str(tmp_path / "ill.png")
    p.look.render.engine, p.look.render.quality = "CYCLES", "PREVIEW"
    before = live.settings(sc)
    seen = []
    handler = lambda scene, *a: seen.append(live.settings(scene))  # noqa: E731
    bpy.app.handlers.render_pre.append(handler)
    try:
        assert bpy.ops.npr_anatomy.render_illustration() == {"FINISHED"}
    finally:
        bpy.app.handlers.render_pre.remove(handler)
    assert seen and seen[0]["engine"] == "CYCLES"
    assert seen[0]["cycles_samples"] == render_mod.cycles_samples("PREVIEW", None)
    after = live.settings(sc)
    same = ("engine", "cycles_samples", "cycles_preview_samples", "taa_render", "taa_viewport")
    assert {k: after[k] for k in same} == {k: before[k] for k in same}
    # the grid follows the illustration's 48x48: DRAFT's own, far inside the live budget
    assert (after["tile"], after["slices"]) == ("1", DRAFT["eevee_slices"])
    assert sc.render.engine == "BLENDER_EEVEE" and (tmp_path / "ill.png").exists()


def test_the_panel_draws_the_switch_and_says_what_hatching_needs_on_froxels(panel_scan):
    lay = layout_check.draw(panels.NPR_ANATOMY_PT_main, bpy.context)
    assert "npr_anatomy_live_engine" in lay.props_drawn() and not lay.untold()
    note = [c for c in lay.calls if c[0] == "label" and "froxels" in c[1]]
    assert not note, "no note for a look without a pattern in pixels"
    panel_scan.npr_anatomy.look.levels[0].shading = "HATCHING"
    lay = layout_check.draw(panels.NPR_ANATOMY_PT_main, bpy.context)
    assert [c for c in lay.calls if c[0] == "label" and "froxels" in c[1]]
    bpy.context.scene.npr_anatomy_live_engine = "CYCLES"  # Cycles draws it exactly: no note
    lay = layout_check.draw(panels.NPR_ANATOMY_PT_main, bpy.context)
    assert not [c for c in lay.calls if c[0] == "label" and "froxels" in c[1]]


def test_the_froxel_note_names_only_what_eevee_draws_short_of_cycles():
    """The lit spheres (read at the nearest texel) and X-Toon (at twice the render samples) are above
    Cycles DRAFT in EEVEE: no note; hatching is under it, and so is a look that holds its step at one
    voxel or has a label level while its FINAL steps one voxel: a note each; the shipped brain MRI and
    label looks, whose FINAL steps half a voxel, get none for that (the label look's is for its hatching)."""
    look = Look()
    assert eevee.froxel_note(look) == ""
    for style in ("MATCAP", "TOON", "TWO_TONE", "XTOON"):
        look.levels[0].shading = style
        assert eevee.froxel_note(look) == "", style
    look.levels[0].shading = "HATCHING"
    assert eevee.froxel_note(look).startswith("Hatching in EEVEE: 0.3 dB short")
    look.levels[0].shading = "PHONG"
    look.render.max_step = 1.0
    assert eevee.froxel_note(look).startswith("Thin surfaces in EEVEE")
    look.render.final_step = 0.5
    assert eevee.froxel_note(look) == ""
    look.render.max_step, look.render.final_step = 2.0, 1.0
    look.levels[0].labels = "liver"
    assert eevee.froxel_note(look).startswith("Label levels in EEVEE")
    look.render.final_step = 0.5
    assert eevee.froxel_note(look) == ""
    shipped = {
        name: config.load(os.path.join(ROOT, "sample_configs", f"{name}.toml"), need_scan=False).look
        for name in ("mri_brain_gyri", "ct_labels_liver_focus")
    }
    assert eevee.froxel_note(shipped["mri_brain_gyri"]) == ""
    assert eevee.froxel_note(shipped["ct_labels_liver_focus"]).startswith("Hatching"), "its hatched vertebrae"
