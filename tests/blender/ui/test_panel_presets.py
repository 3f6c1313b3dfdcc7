# SPDX-License-Identifier: GPL-3.0-or-later
"""The side panel's presets (shipped looks, load, save) and Render Illustration: what the panel
saves and renders is what the command line renders."""

from __future__ import annotations

import dataclasses
import os

import bpy
import numpy as np
import pytest

from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.ui import panels as panel
from npr_anatomy_addon.ui import props


@pytest.fixture
def scan(panel_scan):
    return panel_scan


def test_shipped_looks_load_and_save_round_trip(scan, tmp_path):
    looks = panel.shipped_looks()
    assert len(looks) >= 6
    for path in looks:
        assert bpy.ops.npr_anatomy.load_look(filepath=path) == {"FINISHED"}, path
        ill = config.load(path, need_scan=False)
        got = props.read_illustration(scan)
        a, b = got.look.to_dict(), ill.look.to_dict()
        assert _close(a, b), path
        assert _close(dataclasses.asdict(got.camera), dataclasses.asdict(ill.camera))
        if ill.look.modality in ("ANY", "OTHER", "MRI", "MRI_T1", "MRI_T2"):  # an MRI look: applied, with a note
            assert props.error(scan) == "", path
        else:  # a look made for CT on a scan whose file does not say what it is
            assert "the look is made for" in props.error(scan), path
    out = tmp_path / "saved.toml"
    assert bpy.ops.npr_anatomy.save_look(filepath=str(out)) == {"FINISHED"}
    again = config.load(out, need_scan=False)
    assert _close(again.look.to_dict(), props.read_illustration(scan).look.to_dict())
    assert again.scan == "" and "[scan" not in out.read_text()  # a look file: portable to any scan


def test_load_look_reports_a_bad_file(scan, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[look.render]\nengine = "POVRAY"\n')  # a look-only file: no [scan] needed
    before = props.read_illustration(scan).look.to_dict()
    with pytest.raises(RuntimeError, match="engine"):
        bpy.ops.npr_anatomy.load_look(filepath=str(bad))
    assert props.read_illustration(scan).look.to_dict() == before


def _close(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return abs(a - b) < 1e-5
    return a == b


def test_panel_render_equals_script_render_of_saved_look(scan, tmp_path):
    """What the panel shows, saved as a config, renders identically from the command line."""
    from PIL import Image

    from npr_anatomy_addon.__main__ import main
    from npr_anatomy_addon.core.png_metadata import CONFIG_KEY

    p = scan.npr_anatomy
    p.look.levels[0].shading = "TWO_TONE"
    p.look.render.quality = "DRAFT"
    p.output.size = (64, 48)
    p.output.transparent = False
    p.output.background_color = (1.0, 1.0, 1.0)
    p.camera.azimuth = 30
    p.output_path = str(tmp_path / "panel.png")
    assert bpy.ops.npr_anatomy.render_illustration() == {"FINISHED"}
    assert bpy.ops.npr_anatomy.save_look(filepath=str(tmp_path / "look.toml")) == {"FINISHED"}
    panel_img = Image.open(tmp_path / "panel.png")
    assert panel_img.size == (64, 48)
    assert "TWO_TONE" in panel_img.text[CONFIG_KEY]
    assert (
        main(
            [
                "render",
                str(tmp_path / "look.toml"),
                "--scan",
                scan_object.scan_meta(scan)["source"],
                "--output",
                str(tmp_path / "cli.png"),
                "--cache-dir",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    a = np.asarray(panel_img).astype(int)
    b = np.asarray(Image.open(tmp_path / "cli.png")).astype(int)
    assert np.abs(a - b).max() <= 2


def test_panel_renders_exr_and_turntable(scan, tmp_path):
    p = scan.npr_anatomy
    p.look.render.quality = "DRAFT"
    p.output.size = (24, 24)
    p.output.exr = True
    p.output.turntable = 2
    p.output_path = str(tmp_path / "out" / "spin.png")
    assert bpy.ops.npr_anatomy.render_illustration() == {"FINISHED"}
    assert sorted(os.listdir(tmp_path / "out")) == [
        "spin_0001.exr",
        "spin_0001.png",
        "spin_0002.exr",
        "spin_0002.png",
        "spin_turntable.gif",
    ]


def test_render_illustration_needs_a_writable_place(scan):
    scan.npr_anatomy.output_path = ""
    with pytest.raises(RuntimeError, match="save the .blend"):
        bpy.ops.npr_anatomy.render_illustration()


def test_panel_exports_line_art_beside_the_png(scan, tmp_path):
    """*Export Line Art*: the illustration's PNG and its layered SVG, one layer per level; the look's
    own SVG switch stays as it was."""
    import xml.etree.ElementTree as ET

    p = scan.npr_anatomy
    p.look.render.quality = "DRAFT"
    p.output.size = (48, 48)
    p.output_path = str(tmp_path / "plate.png")
    assert not p.output.svg
    assert bpy.ops.npr_anatomy.export_line_art() == {"FINISHED"}
    assert {"plate.png", "plate.svg"} <= set(os.listdir(tmp_path))
    root = ET.parse(tmp_path / "plate.svg").getroot()
    labels = [g.get("{http://www.inkscape.org/namespaces/inkscape}label") for g in root]
    assert root.get("viewBox") == "0 0 48 48" and labels[-2:] == ["skin", "bone"]
    assert not p.output.svg
