# SPDX-License-Identifier: GPL-3.0-or-later
"""The side panel: properties drive the material live, survive save/reload and undo, can be
keyframed, round-trip through config files, and every panel draws for every style."""

from __future__ import annotations

import dataclasses

import bpy
import numpy as np
import pytest
from support import layout_check
from support.paths import HEAD_SMALL
from support.scene import no_post_effects

from npr_anatomy_addon.look.levels import SHADING_STYLES
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.ui import panels as panel
from npr_anatomy_addon.ui import props, tf_plot
from shader_nodes.handle import NprMaterial
from shader_nodes.material import level_values
from shader_nodes.styles import STYLES


@pytest.fixture
def scan(panel_scan):
    return panel_scan


def handle(obj) -> NprMaterial:
    return NprMaterial(obj.data.materials[0])


def assert_level_nodes_follow(obj, i):
    look = props.read_look(obj)
    node = handle(obj).level(i)
    for name, value in level_values(look.levels[i]).items():
        got = node.inputs[name].default_value
        got = tuple(got)[:3] if hasattr(got, "__len__") else got
        assert np.allclose(got, value, atol=1e-6), (name, got, value)


def _range_values(pg, name):
    rna = pg.bl_rna.properties[name]
    lo, hi = rna.soft_min, rna.soft_max
    return [lo, lo + (hi - lo) * 0.37, hi]


def _style_groups(level):
    attr = STYLES[level.shading].attr
    groups = [(level.contours, "contours"), (level.abstraction, "abstraction")]
    if attr:
        groups.append((getattr(level, attr), attr))
    return groups


def test_every_level_property_drives_its_node_value(scan):
    """Each slider, colour and toggle of each style, through its range: the look read back from the
    properties has the value, and the material's node sockets follow."""
    level = scan.npr_anatomy.look.levels[0]
    for style in SHADING_STYLES:
        level.shading = style
        for pg, _ in _style_groups(level):
            for name, rna in pg.bl_rna.properties.items():
                if name == "rna_type" or rna.is_readonly:
                    continue
                if rna.type == "FLOAT" and rna.array_length == 0:
                    for v in _range_values(pg, name):
                        setattr(pg, name, v)
                        assert getattr(pg, name) == pytest.approx(v, rel=1e-5)
                        assert_level_nodes_follow(scan, 0)
                elif rna.type == "FLOAT" and rna.subtype == "COLOR":
                    setattr(pg, name, (0.2, 0.5, 0.9))
                    assert_level_nodes_follow(scan, 0)
                elif rna.type == "FLOAT":
                    setattr(
                        pg,
                        name,
                        [
                            rna.soft_min + (rna.soft_max - rna.soft_min) * k / rna.array_length
                            for k in range(rna.array_length)
                        ],
                    )
                    assert_level_nodes_follow(scan, 0)
                elif rna.type in {"BOOLEAN", "INT"}:
                    old = getattr(pg, name)
                    setattr(pg, name, (not old) if rna.type == "BOOLEAN" else rna.hard_min)
                    assert_level_nodes_follow(scan, 0)
                    setattr(pg, name, old)
                    assert_level_nodes_follow(scan, 0)
        assert props.error(scan) == ""


def test_transfer_function_sliders_change_the_ramp_only(scan):
    tf = scan.npr_anatomy.look.transfer_function
    ramp = handle(scan).transfer_function
    groups = {n.name: n.node_tree for n in handle(scan).nodes if n.type == "GROUP"}
    for value in (0.0, 0.4, 1.0):
        tf.skin.opacity = value
        pts = props.read_look(scan).transfer_function.points()
        assert len(ramp.elements) == len(pts)
        for el, p in zip(ramp.elements, pts):
            assert el.position == pytest.approx(p.density, abs=1e-5)
            assert el.color[3] == pytest.approx(p.opacity, abs=1e-5)
    assert any(el.color[3] == pytest.approx(1.0) and abs(el.position - 0.3) < 0.1 for el in ramp.elements)
    tf.opacity_scale = 5.0
    assert handle(scan).opacity_scale.default_value == pytest.approx(5.0 / 0.001)
    # no level group was rebuilt by transfer-function edits
    assert {n.name: n.node_tree for n in handle(scan).nodes if n.type == "GROUP"} == groups


def test_style_switch_rebuilds_that_level_only(scan):
    levels = scan.npr_anatomy.look.levels
    skin_group = handle(scan).level(1).node_tree
    n_nodes = len(handle(scan).nodes)
    levels[0].shading = "TOON"
    assert "TOON" in handle(scan).level(0).node_tree.name
    assert handle(scan).level(1).node_tree == skin_group
    assert len(handle(scan).nodes) == n_nodes
    assert_level_nodes_follow(scan, 0)


def test_threshold_in_original_units(scan):
    level = scan.npr_anatomy.look.levels[0]
    m = scan_object.scan_meta(scan)["mapping"]
    level.threshold_value = m["low"] + 0.55 * (m["high"] - m["low"])
    assert level.min_density == pytest.approx(0.55, abs=1e-5)
    w = handle(scan).weight(0)
    assert w.inputs["From Min"].default_value == pytest.approx(0.55 - 0.01, abs=1e-5)


def test_toon_tones_and_hatching_layers_follow_counts(scan):
    level = scan.npr_anatomy.look.levels[0]
    level.shading = "TOON"
    level.toon.bands = 3
    look = props.read_look(scan)
    assert len(look.levels[0].toon.thresholds) == 2 and len(look.levels[0].toon.tones) == 3
    assert handle(scan).level(0).inputs["Threshold 3"].default_value == 2.0  # unused band off
    # dragging a threshold past the next one keeps them ordered instead of failing
    level.toon.thresholds[0] = 0.9
    assert props.read_look(scan).levels[0].toon.thresholds == sorted(props.read_look(scan).levels[0].toon.thresholds)
    assert props.error(scan) == ""
    level.shading = "HATCHING"
    level.hatching.layers = 2
    assert handle(scan).level(0).inputs["Hatch Threshold 3"].default_value == -1.0


def test_render_settings_and_camera_apply_to_the_scene(scan):
    """The look's engine and quality are Render Illustration's: the scene keeps its live engine (the
    panel's switch, tests/test_live_engine.py); the camera follows the panel."""
    p = scan.npr_anatomy
    bpy.context.scene.npr_anatomy_live_engine = "CYCLES"
    p.look.render.engine = "EEVEE"
    assert bpy.context.scene.render.engine == "CYCLES"
    p.look.render.quality = "FINAL"
    assert bpy.context.scene.cycles.samples == render_mod.QUALITY["DRAFT"]["samples"]
    p.camera.view = "LEFT"
    cam = bpy.context.scene.camera
    centre = sum(camera_mod.world_bounds(scan, "tissue_bounds"), start=scan.location * 0) / 2
    assert (cam.location - centre).normalized().x > 0.99


def test_light_object_missing_is_reported_not_raised(scan):
    lighting = scan.npr_anatomy.look.lighting
    lighting.light = "Nope"
    lighting.mode = "OBJECT"
    assert "Nope" in props.error(scan)
    assert handle(scan).use_light_object.default_value == 0.0
    data = bpy.data.lights.new("Key", "SUN")
    light = bpy.data.objects.new("Key", data)
    bpy.context.scene.collection.objects.link(light)
    lighting.light = "Key"
    assert props.error(scan) == ""
    assert handle(scan).use_light_object.default_value == 1.0


def _render(path, size=48):
    sc = bpy.context.scene
    sc.render.resolution_x = sc.render.resolution_y = size
    render_mod.render_to_file(sc, str(path))
    from PIL import Image

    return np.asarray(Image.open(path)).astype(np.int16)


def test_save_and_reload_keeps_the_look(scan, tmp_path):
    p = scan.npr_anatomy
    p.look.levels[0].shading = "TOON"
    p.look.levels[0].toon.bands = 3
    p.look.transfer_function.skin.opacity = 0.2
    p.look.levels[1].abstraction.saturation_factor = 3.0
    p.look.render.quality = "DRAFT"
    p.camera.view = "LEFT"
    before_look = props.read_illustration(scan)
    name = scan.name
    before = _render(tmp_path / "before.png")
    blend = tmp_path / "look.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    obj = bpy.data.objects[name]
    assert props.read_illustration(obj).look.to_dict() == before_look.look.to_dict()
    assert dataclasses.asdict(props.read_illustration(obj).camera) == dataclasses.asdict(before_look.camera)
    after = _render(tmp_path / "after.png")
    assert np.abs(after - before).max() <= 4


def test_undo_restores_value_and_material(scan):
    bpy.ops.ed.undo_push(message="before")
    level = scan.npr_anatomy.look.levels[0]
    level.contours.threshold = 0.7
    bpy.ops.ed.undo_push(message="slider")
    assert handle(scan).level(0).inputs["Contour Threshold"].default_value == pytest.approx(0.7)
    bpy.ops.ed.undo()
    obj = bpy.data.objects["headsq"]
    assert obj.npr_anatomy.look.levels[0].contours.threshold == pytest.approx(0.3)
    assert handle(obj).level(0).inputs["Contour Threshold"].default_value == pytest.approx(0.3)


def test_keyframed_skin_opacity_animates_the_material(scan):
    skin = scan.npr_anatomy.look.transfer_function.skin
    sc = bpy.context.scene
    skin.opacity = 0.0
    scan.keyframe_insert("npr_anatomy.look.transfer_function.skin.opacity", frame=1)
    skin.opacity = 0.8
    scan.keyframe_insert("npr_anatomy.look.transfer_function.skin.opacity", frame=11)
    ramp = handle(scan).transfer_function

    def skin_alpha():
        return max(el.color[3] for el in ramp.elements if el.position < 0.4)

    sc.frame_set(1)
    assert skin_alpha() == pytest.approx(0.0, abs=1e-4)
    sc.frame_set(6)
    assert 0.2 < skin_alpha() < 0.6
    sc.frame_set(11)
    assert skin_alpha() == pytest.approx(0.8, abs=1e-4)


def test_every_panel_draws_for_every_style(scan):
    p = scan.npr_anatomy
    classes = [c for c in panel.CLASSES if issubclass(c, (bpy.types.Panel, bpy.types.Menu))]
    untold = set()  # drawn properties and operators without a tooltip
    for i in range(len(p.look.levels)):
        p.active_level = i
        for style in SHADING_STYLES:
            p.look.levels[i].shading = style
            for flag in (False, True):
                p.look.levels[i].contours.enabled = flag
                p.look.levels[i].abstraction.saturation = flag
                p.look.lighting.mode = "OBJECT" if flag else "HEADLIGHT"
                p.output.transparent = flag
                drawn = set()
                for cls in classes:
                    lay = layout_check.draw(cls, bpy.context)
                    drawn |= lay.props_drawn()
                    untold |= lay.untold()
                expected = {
                    "PHONG": {"ambient", "diffuse"},
                    "TOON": {"bands", "tones"},
                    "TWO_TONE": {"cool", "warm"},
                    "HATCHING": {"spacing", "angle", "layers"},
                    "XTOON": {"texture"},
                    "MATCAP": {"sphere", "spheres"},
                    "NONE": set(),
                }
                assert expected[style] <= drawn, (style, drawn)
                for other, names in expected.items():
                    if other != style:
                        assert not names & drawn, (style, other)
                assert ("gradient_gate" in drawn) == flag
                assert ("saturation_factor" in drawn) == flag
                assert {
                    "opacity",
                    "center",
                    "width",
                    "opacity_scale",
                    "engine",
                    "quality",
                    "view",
                    "size",
                    "exr",
                    "turntable",
                    "level_tab",
                    "threshold_value" if i == 0 else "name",
                } <= drawn
    p.look.levels[0].xtoon.texture = props.CUSTOM_TEXTURE
    p.look.levels[0].shading = "XTOON"
    p.active_level = 0
    assert "texture_path" in layout_check.draw(panel.NPR_ANATOMY_PT_levels, bpy.context).props_drawn()
    assert not untold, sorted(untold)  # every property and operator the panel draws has a tooltip


def test_image_effects_panel_and_scene_follow_the_properties(scan):
    post = scan.npr_anatomy.look.post
    sc = bpy.context.scene
    for method in ("KUWAHARA", "ANISOTROPIC_KUWAHARA", "BILATERAL"):
        post.abstraction.method = method
        drawn = layout_check.draw(panel.NPR_ANATOMY_PT_post, bpy.context).props_drawn()
        assert {"size", "where"} <= drawn and (("threshold" in drawn) == (method == "BILATERAL"))
    assert sc.compositing_node_group is not None and sc.render.use_compositing
    post.abstraction.where = "ALL"
    assert [vl.name for vl in sc.view_layers] == ["ViewLayer"]  # no mask needed
    for method in ("SOBEL", "PREWITT", "DOG"):
        post.edges.method = method
        post.edges.source = "DEPTH"
        drawn = layout_check.draw(panel.NPR_ANATOMY_PT_post, bpy.context).props_drawn()
        assert {"source", "threshold", "color", "strength", "where"} <= drawn
        assert ("width" in drawn) == (method == "DOG")
    assert "NPR Aux" in sc.view_layers and sc.view_layers["NPR Aux"]["npr_layer_mode"] == 2
    assert handle(scan).layer_mode is not None  # the material reads the layer mode
    post.edges.method = post.abstraction.method = "NONE"
    assert [vl.name for vl in sc.view_layers] == ["ViewLayer"] and no_post_effects(sc)
    assert handle(scan).layer_mode is None


def test_panel_without_a_scan_offers_import(addon):
    lay = layout_check.draw(panel.NPR_ANATOMY_PT_main, bpy.context)
    assert "npr_anatomy.import_scan" in lay.operators_drawn()
    assert ("menu", "NPR_ANATOMY_MT_add_sample") in lay.calls
    assert not panel.NPR_ANATOMY_PT_levels.poll(bpy.context)


def test_scan_info_is_shown(scan):
    texts = layout_check.draw(panel.NPR_ANATOMY_PT_main, bpy.context).texts()
    meta = scan_object.scan_meta(scan)
    assert any("x".join(map(str, meta["size"])) in t.replace(" ", "") for t in texts)
    assert any("mm" in t for t in texts) and any("headsq" in t for t in texts)
    assert "Modality: Other" in texts  # scanner numbers, no DICOM tag
    assert any(t.startswith("Otsu: 4 classes, bounds") for t in texts), texts


def test_transfer_function_plot_shows_histogram_curve_and_threshold(scan):
    look = props.read_look(scan)
    img = tf_plot.plot_pixels(look, scan_object.scan_meta(scan)["histogram"])
    h, w, _ = img.shape
    grey_bars = np.isclose(img[..., 0], 0.32) & np.isclose(img[..., 2], 0.32)
    assert grey_bars.sum() > 0.02 * h * w
    # the bone peak (opacity 0.9) fills most of the height at its centre, in its colour
    x = int(look.transfer_function.bone.center * w)
    col = img[:, x, :3]
    greys = np.all(np.isclose(col, 0.13) | np.isclose(col, 0.32), axis=1)
    assert (~greys).sum() >= 0.8 * h
    x_thr = int(look.levels[0].min_density * w)
    assert np.all(img[::2, x_thr, :3] == 1.0)
    assert tuple(panel.plot_preview(scan).image_size) == tf_plot.PLOT_SIZE


def test_extra_points_and_levels_can_be_added_and_removed(scan):
    tf = scan.npr_anatomy.look.transfer_function
    assert bpy.ops.npr_anatomy.point_add() == {"FINISHED"}
    tf.extra_points[0].density = 0.62
    tf.extra_points[0].opacity = 0.7
    pts = props.read_look(scan).transfer_function.points()
    assert any(abs(p.density - 0.62) < 1e-5 and abs(p.opacity - 0.7) < 1e-5 for p in pts)
    assert len(handle(scan).transfer_function.elements) == len(pts)
    assert bpy.ops.npr_anatomy.point_remove() == {"FINISHED"}
    assert len(tf.extra_points) == 0
    assert bpy.ops.npr_anatomy.level_add() == {"FINISHED"}
    assert len(scan.npr_anatomy.look.levels) == 3
    assert handle(scan).level_count == 3
    assert bpy.ops.npr_anatomy.level_remove() == {"FINISHED"}
    assert [lv.name for lv in scan.npr_anatomy.look.levels] == ["bone", "skin"]


def test_reimport_with_other_settings_keeps_look_and_object(scan, cache_dir):
    scan.npr_anatomy.look.levels[0].shading = "HATCHING"
    old_vdb = scan.data.filepath
    assert bpy.ops.npr_anatomy.reimport_scan("EXEC_DEFAULT", smoothing=2.0, orientation="LPI") == {"FINISHED"}
    obj = bpy.data.objects["headsq"]
    assert scan_object.scan_meta(obj)["settings"]["smoothing"] == 2.0
    assert obj.data.filepath != old_vdb
    assert obj.npr_anatomy.look.levels[0].shading == "HATCHING"
    assert "HATCHING" in handle(obj).level(0).node_tree.name
    assert len(bpy.data.volumes) == 1
    drawn = layout_check.draw(panel.NPR_ANATOMY_PT_levels, bpy.context).props_drawn()
    assert "filtered" not in drawn
    # on demand: a 3D filter by re-importing; then each level can use it
    assert bpy.ops.npr_anatomy.reimport_scan("EXEC_DEFAULT", filter="BOX", filter_radius=2.0, orientation="LPI") == {
        "FINISHED"
    }
    obj = bpy.data.objects["headsq"]
    assert "density_filtered" in {g.name for g in obj.data.grids}
    assert "filtered" in layout_check.draw(panel.NPR_ANATOMY_PT_levels, bpy.context).props_drawn()
    obj.npr_anatomy.look.levels[0].filtered = True
    assert handle(obj).filtered_use(0).outputs[0].default_value == 1.0


def test_objects_made_by_scripts_get_panel_settings_from_their_material(addon, cache_dir):
    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.volume import pipeline

    look = Look()
    look.levels[0].shading = "XTOON"
    look.levels[0].xtoon.texture = "charcoal"
    prepared = pipeline.prepare_volume(HEAD_SMALL, ImportSettings(orientation="LPI"), cache_dir)
    obj = scan_object.create_scan_object(prepared, look=look)
    bpy.context.view_layer.objects.active = obj
    assert not obj.npr_anatomy.initialized
    lay = layout_check.draw(panel.NPR_ANATOMY_PT_main, bpy.context)
    assert "npr_anatomy.use_settings" in lay.operators_drawn()
    assert bpy.ops.npr_anatomy.use_settings() == {"FINISHED"}
    assert obj.npr_anatomy.look.levels[0].shading == "XTOON"
    assert obj.npr_anatomy.look.levels[0].xtoon.texture == "charcoal"


def test_unregister_leaves_nothing(fresh):
    import npr_anatomy_addon

    handlers_before = {k: len(getattr(bpy.app.handlers, k)) for k in ("frame_change_post", "render_complete")}
    npr_anatomy_addon.register()
    assert hasattr(bpy.types.Object, "npr_anatomy")
    npr_anatomy_addon.unregister()
    assert not hasattr(bpy.types.Object, "npr_anatomy")
    from npr_anatomy_addon.ui import registration

    for cls in [c for m in registration.MODULES for c in m.CLASSES]:
        assert not getattr(cls, "is_registered", False), cls
    assert props.previews() is None
    assert {k: len(getattr(bpy.app.handlers, k)) for k in handlers_before} == handlers_before
    assert not [n for n in dir(bpy.types) if n.startswith("NPR_ANATOMY")]


def test_render_quality_keeps_the_numbers_older_blend_files_saved(scan):
    """PREVIEW came in front of DRAFT and FINAL: a .blend saved before it stores DRAFT as 0 and
    FINAL as 1, and must open with the same qualities."""
    items = scan.npr_anatomy.look.render.bl_rna.properties["quality"].enum_items
    assert [i.identifier for i in items] == ["PREVIEW", "DRAFT", "FINAL"]
    assert (items["DRAFT"].value, items["FINAL"].value, items["PREVIEW"].value) == (0, 1, 2)
