# SPDX-License-Identifier: GPL-3.0-or-later
"""Render Plate from the panel: the scene's plate settings (saved in the .blend) give a plate of the scan's
illustration (SVG, PNG at the dpi, PDF); a plate without views is refused in words, nothing written."""

from __future__ import annotations

import bpy
import pytest
from PIL import Image


def test_render_plate_writes_the_page_from_the_scenes_settings(panel_scan, tmp_path):
    sc, p = bpy.context.scene, panel_scan.npr_anatomy
    p.look.render.quality = "PREVIEW"
    s = sc.npr_anatomy_plate
    s.paper, s.orientation, s.views, s.dpi = "A4", "landscape", {"ANTERIOR", "SUPERIOR"}, 20.0
    s.path = str(tmp_path / "head_plate.svg")
    assert bpy.ops.npr_anatomy.render_plate() == {"FINISHED"}
    svg = (tmp_path / "head_plate.svg").read_text()
    assert 'width="297mm"' in svg and 'height="210mm"' in svg and "Anterior" in svg and "Superior" in svg
    with Image.open(tmp_path / "head_plate.png") as im:
        assert im.size == (round(297 / 25.4 * 20), round(210 / 25.4 * 20))
    assert (tmp_path / "head_plate.pdf").read_bytes().startswith(b"%PDF")
    assert sorted(f.name for f in tmp_path.iterdir() if f.name.startswith("npr-plate")) == []  # no leftovers


def test_the_plate_settings_are_saved_and_no_views_is_refused(panel_scan, tmp_path):
    s = bpy.context.scene.npr_anatomy_plate
    s.paper, s.dpi, s.views = "LETTER", 150.0, set()
    s.path = str(tmp_path / "none.svg")
    with pytest.raises(RuntimeError, match="1 to 4"):
        bpy.ops.npr_anatomy.render_plate()
    assert not list(tmp_path.glob("none.*"))
    path = str(tmp_path / "plate.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    s = bpy.context.scene.npr_anatomy_plate
    assert (s.paper, s.dpi) == ("LETTER", 150.0)
