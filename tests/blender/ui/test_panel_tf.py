# SPDX-License-Identifier: GPL-3.0-or-later
"""The panel as illustrators expect it: the transfer function dragged on Blender's own colour ramp
widget (look and material follow, a loaded look updates the widget, undo restores both), shift and
stretch (keyframeable), and the user's look library in the presets menu with thumbnails."""

from __future__ import annotations

import os

import bpy
import numpy as np
import pytest
from PIL import Image
from support import layout_check
from support.paths import ROOT

from npr_anatomy_addon.look import transfer_edit as tf_edit
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.ui import look_library, panels, prefs, props, registration
from shader_nodes.handle import NprMaterial


@pytest.fixture
def scan(panel_scan):
    return panel_scan


def _ramp(obj):
    return NprMaterial(obj.data.materials[0]).transfer_function


def _elements(obj):
    return [(round(e.position, 5), tuple(round(c, 5) for c in e.color)) for e in _ramp(obj).elements]


def _drawn(obj):
    _, pts = tf_edit.drawn(props.read_look(obj), scan_object.scan_meta(obj))
    return [(round(p.density, 5), tuple(round(c, 5) for c in (*p.color, p.opacity))) for p in pts]


def _edge(obj, name="bone", side=-1):
    """Index of a peak's plateau edge in the ramp (side -1: lower, +1: upper)."""
    shown, _ = tf_edit.drawn(props.read_look(obj), scan_object.scan_meta(obj))
    peak = getattr(shown, name)
    x = peak.center + side * peak.width / 2
    return min(range(len(_ramp(obj).elements)), key=lambda j: abs(_ramp(obj).elements[j].position - x))


def test_the_panel_draws_the_ramp_widget(scan):
    calls = layout_check.draw(panels.NPR_ANATOMY_PT_transfer, bpy.context).calls
    assert any(c[0] == "color_ramp" for c in calls)
    assert {"shift", "stretch"} <= layout_check.draw(panels.NPR_ANATOMY_PT_transfer, bpy.context).props_drawn()


def test_dragging_a_point_moves_the_peak_and_the_material_and_undo_restores_both(scan):
    tf = scan.npr_anatomy.look.transfer_function
    before = (tf.bone.center, tf.bone.width)
    assert _elements(scan) == _drawn(scan), "the widget shows what the look draws"
    bpy.ops.ed.undo_push(message="before drag")
    k = _edge(scan)
    old = _ramp(scan).elements[k].position
    _ramp(scan).elements[k].position = old - 0.05  # drag the bone plateau's lower edge left
    bpy.context.view_layer.update()  # what Blender does after a widget edit
    tf = bpy.data.objects["headsq"].npr_anatomy.look.transfer_function
    assert tf.bone.width == pytest.approx(before[1] + 0.05, abs=1e-4)
    assert tf.bone.center == pytest.approx(before[0] - 0.025, abs=1e-4)
    obj = bpy.data.objects["headsq"]
    assert _elements(obj) == _drawn(obj), "the ramp holds the look's points again"
    bpy.ops.ed.undo_push(message="drag")
    bpy.ops.ed.undo()
    obj = bpy.data.objects["headsq"]
    tf = obj.npr_anatomy.look.transfer_function
    assert (tf.bone.center, tf.bone.width) == pytest.approx(before, abs=1e-6)
    assert _elements(obj) == _drawn(obj)


def test_colour_opacity_add_and_remove_on_the_widget(scan):
    ramp = _ramp(scan)
    k = _edge(scan)
    ramp.elements[k].color = (0.2, 0.4, 0.9, 0.5)  # recolour the bone plateau, half opaque
    bpy.context.view_layer.update()
    bone = scan.npr_anatomy.look.transfer_function.bone
    assert tuple(bone.color) == pytest.approx((0.2, 0.4, 0.9)) and bone.opacity == pytest.approx(0.5)
    n = len(ramp.elements)
    ramp.elements.new(0.43).color = (1.0, 0.0, 0.0, 0.3)  # a new point between skin and bone
    bpy.context.view_layer.update()
    extra = scan.npr_anatomy.look.transfer_function.extra_points
    assert len(extra) == 1 and extra[0].density == pytest.approx(0.43, abs=1e-5)
    assert extra[0].opacity == pytest.approx(0.3) and len(_ramp(scan).elements) == n + 1
    ramp = _ramp(scan)
    idx = next(i for i, e in enumerate(ramp.elements) if abs(e.position - 0.43) < 1e-5)
    ramp.elements.remove(ramp.elements[idx])
    ramp.id_data.update_tag()  # the widget's delete button tags the material (RNA remove does not)
    bpy.context.view_layer.update()
    assert len(scan.npr_anatomy.look.transfer_function.extra_points) == 0
    assert _elements(scan) == _drawn(scan)


def test_a_loaded_look_updates_the_widget(scan):
    path = os.path.join(ROOT, "sample_configs", "hatched_skull.toml")
    assert bpy.ops.npr_anatomy.load_look(filepath=path) == {"FINISHED"}
    assert _elements(scan) == _drawn(scan)


def test_shift_and_stretch_move_every_point_and_the_thresholds_and_can_be_keyframed(scan):
    look = scan.npr_anatomy.look
    tf = look.transfer_function
    base = [p for p, _ in _elements(scan)]
    bone_threshold = props.read_look(scan).levels[0].min_density
    tf.shift = 0.05
    moved = [p for p, _ in _elements(scan)]
    inner = [(a, b) for a, b in zip(base, moved) if 0.0 < a < 0.94]
    assert inner and all(b == pytest.approx(a + 0.05, abs=1e-4) for a, b in inner)
    w = NprMaterial(scan.data.materials[0]).weight(0)
    assert w.inputs["From Min"].default_value == pytest.approx(bone_threshold + 0.05 - look.level_blend / 2, abs=1e-5)
    tf.shift, tf.stretch = 0.0, 2.0
    shown, _ = tf_edit.drawn(props.read_look(scan), scan_object.scan_meta(scan))
    assert shown.bone.width == pytest.approx(min(1.0, 2 * tf.bone.width))
    tf.stretch = 1.0
    assert [p for p, _ in _elements(scan)] == pytest.approx(base, abs=1e-6)
    # keyframed: the whole function slides over the frames
    tf.shift = 0.0
    tf.keyframe_insert("shift", frame=1)
    tf.shift = 0.1
    tf.keyframe_insert("shift", frame=10)
    bpy.context.scene.frame_set(10)
    assert [p for p, _ in _elements(scan)][2] == pytest.approx(base[2] + 0.1, abs=1e-4)
    bpy.context.scene.frame_set(1)
    assert [p for p, _ in _elements(scan)] == pytest.approx(base, abs=1e-4)


def test_a_saved_look_is_in_the_presets_menu_with_its_thumbnail(scan, tmp_path, monkeypatch):
    library = tmp_path / "my looks"
    monkeypatch.setattr(prefs, "look_library", lambda context=None: str(library))
    scan.npr_anatomy.look.levels[0].shading = "TOON"
    path = library / "my toon.toml"
    assert look_library.folder() == str(library)
    assert bpy.ops.npr_anatomy.save_look(filepath=str(path)) == {"FINISHED"}
    thumb = look_library.ensure_thumbnail(str(path), wait=True)
    assert thumb and os.path.dirname(thumb) == str(library / ".thumbnails")
    im = np.asarray(Image.open(thumb).convert("RGBA"))
    assert im.shape == (96, 96, 4) and im[..., 3].max() > 200, "a real render of the look"
    menu = layout_check.draw(panels.NPR_ANATOMY_MT_presets, bpy.context)
    mine = [c for c in menu.calls if c[0] == "operator" and c[2].get("text") == "My toon"]
    assert mine and "icon_value" in mine[0][2], "listed with its thumbnail as the icon"
    # (without a window Blender makes no icons, so the id is 0 here: the preview itself is loaded)
    assert tuple(look_library._icons[thumb].image_size) == (96, 96)
    assert any(c[0] == "operator" and c[2].get("text") == "Hatched skull" for c in menu.calls), "shipped looks too"
    # a changed look gets a new thumbnail (the name holds the file's hash)
    path.write_text(path.read_text() + "\n# edited\n")
    assert look_library.thumbnail_path(str(path)) != thumb


def test_every_property_and_operator_of_the_add_on_has_a_tooltip(addon):
    """Not only the drawn ones (the layout test checks those): every operator, every property of every
    property group, of the preferences and of the operators, has a description (from the schema's docs)."""
    base = set()
    for t in (bpy.types.Operator, bpy.types.PropertyGroup, bpy.types.AddonPreferences):
        base |= {p.identifier for p in t.bl_rna.properties}
    missing = []
    for cls in [c for m in registration.MODULES for c in m.CLASSES]:  # every class the add-on registers
        if issubclass(cls, bpy.types.Operator):
            mod, name = cls.bl_idname.split(".")
            rna = getattr(getattr(bpy.ops, mod), name).get_rna_type()
            if not rna.description:
                missing.append(cls.bl_idname)
        elif issubclass(cls, (bpy.types.PropertyGroup, bpy.types.AddonPreferences)):
            rna = cls.bl_rna
        else:
            continue
        missing += [
            f"{cls.__name__}.{p.identifier}"
            for p in rna.properties
            if p.identifier not in base and not p.is_hidden and not p.description
        ]
    assert not missing, missing


def test_the_widget_handler_survives_a_material_that_is_not_an_npr_material(scan, capfd):
    tree = scan.data.materials[0].node_tree
    tree.nodes.remove(tree.nodes["NPR Transfer Function"])  # e.g. a user edited the material by hand
    tree.nodes.new("ShaderNodeValToRGB")
    scan.data.materials[0].diffuse_color = (1, 0, 0, 1)
    bpy.context.view_layer.update()
    bpy.context.view_layer.update()
    err = capfd.readouterr()
    assert "Traceback" not in err.err + err.out
    assert (err.err + err.out).count("cannot follow its material") == 1
    assert layout_check.draw(panels.NPR_ANATOMY_PT_transfer, bpy.context).calls is not None
