# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed look description, and how the material follows it (values vs. rebuilds)."""

from __future__ import annotations

import bpy
import pytest
from support.paths import HEAD_SMALL

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.levels import LevelStyle
from npr_anatomy_addon.look.model import Look, LookError
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume.pipeline import prepare_volume
from shader_nodes.handle import NprMaterial


def test_round_trip_and_named_errors():
    look = Look().validate()
    assert Look.from_dict(look.to_dict()).to_dict() == look.to_dict()
    bad = look.to_dict()
    bad["levels"][0]["shading"] = "TOOM"
    with pytest.raises(LookError, match=r"levels\[0\]\.shading: 'TOOM'"):
        Look.from_dict(bad)
    bad = look.to_dict()
    bad["levels"][1]["two_tone"]["cool"] = [0.1, 0.2]
    with pytest.raises(LookError, match=r"levels\[1\]\.two_tone\.cool: expected a colour of 3"):
        Look.from_dict(bad)
    bad = look.to_dict()
    bad["levels"][0]["contours"]["threshold"] = 1.5
    with pytest.raises(LookError, match=r"contours\.threshold: 1\.5 is out of range"):
        Look.from_dict(bad)
    bad = look.to_dict()
    bad["levels"][0]["toon"]["tones"] = [0.5]
    with pytest.raises(LookError, match="tones: expected 5 values"):
        Look.from_dict(bad)
    bad = look.to_dict()
    bad["lighting"]["colour"] = 1
    with pytest.raises(LookError, match="lighting: unknown key"):
        Look.from_dict(bad)
    with pytest.raises(LookError, match="min_density must strictly decrease"):
        Look(levels=[LevelStyle("a", 0.2), LevelStyle("b", 0.5), LevelStyle("c", 0.0)]).validate()


@pytest.fixture
def scan(fresh, tmp_path):
    return scan_object.create_scan_object(prepare_volume(HEAD_SMALL, ImportSettings(orientation="LPI"), tmp_path))


def _groups(mat):
    return [n.node_tree.name for n in mat.node_tree.nodes if n.type == "GROUP"]


def test_parameter_edits_set_values_and_style_switch_rebuilds_one_level(scan):
    mat = scan.data.materials[0]
    nodes_before = sorted(n.name for n in mat.node_tree.nodes)
    groups_before = _groups(mat)
    look = Look()
    look.levels[0].contours.threshold = 0.45
    look.levels[0].phong.shininess = 60.0
    look.levels[1].abstraction.saturation_factor = 3.0
    scan_object.apply_look(scan, look)
    assert sorted(n.name for n in mat.node_tree.nodes) == nodes_before
    assert _groups(mat) == groups_before, "no level rebuilt for parameter edits"
    bone = NprMaterial(mat).level(0)
    assert bone.inputs["Contour Threshold"].default_value == pytest.approx(0.45)
    assert bone.inputs["Shininess"].default_value == pytest.approx(60.0)
    assert NprMaterial(mat).level(1).inputs["Saturation Scale"].default_value == pytest.approx(1 / 3)
    look.levels[1].shading = "HATCHING"
    scan_object.apply_look(scan, look)
    after = _groups(mat)
    assert after[0] == groups_before[0], "the bone level's group is kept"
    assert after[1] != groups_before[1] and "HATCHING" in after[1]
    assert "Spacing" in NprMaterial(mat).level(1).inputs
    assert len([g for g in bpy.data.node_groups if g.get("npr_material") == mat.name]) == 2, "old group removed"


def test_three_levels_render(scan, tmp_path):
    """A third level (e.g. teeth above bone) is just another entry in the list."""
    look = Look()
    teeth = LevelStyle(name="teeth", min_density=0.9, shading="TWO_TONE")
    look.levels = [teeth] + look.levels
    scan_object.apply_look(scan, look.validate())
    mat = scan.data.materials[0]
    assert len(_groups(mat)) == 3
    sc = bpy.context.scene
    sc.render.resolution_x = sc.render.resolution_y = 48
    render_mod.configure_render(sc, scan, "DRAFT")
    camera_mod.frame_camera(sc, scan)
    render_mod.render_to_file(sc, str(tmp_path / "three.png"))
    img = bpy.data.images.load(str(tmp_path / "three.png"))
    import numpy as np

    assert np.array(img.pixels[:])[3::4].max() > 0.9


def test_light_object_must_exist(scan):
    look = Look()
    look.lighting.mode, look.lighting.light = "OBJECT", "Nope"
    mat = scan.data.materials[0]
    before = mat["npr_anatomy_look"]
    look.levels[0].shading = "TOON"
    with pytest.raises(ValueError, match="no light object named 'Nope'"):
        scan_object.apply_look(scan, look)
    assert mat["npr_anatomy_look"] == before, "a failed update changes nothing"
    assert "PHONG" in _groups(mat)[0]
