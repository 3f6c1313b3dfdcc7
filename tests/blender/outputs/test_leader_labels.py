# SPDX-License-Identifier: GPL-3.0-or-later
"""Labels with leader lines on real renders: the phantom's levels (and a placed empty) named where they
show, a level hidden behind an opaque nearer one not named, the abdomen's organs named from its label map
with anchors on their visible pixels; in the PNG (drawn, the canvas widened for the columns) and in the
SVG's ``labels`` layer (editable text and leader paths, as Inkscape lists them); no overlaps, no
crossings."""

from __future__ import annotations

import itertools
import shutil
import subprocess
import xml.etree.ElementTree as ET

import bpy
import numpy as np
import pytest
from PIL import Image
from support.paths import inkscape_env
from support.phantom import BONE_CENTRE, SOFT_CENTRE
from support.stage import Stage

from blender.outputs.test_line_art import (
    _export,
    _look,
    phantom,  # noqa: F401  (the phantom fixture, used by name)
)
from blender.scene.test_label_levels import CT, SEG, only
from blender.scene.test_label_levels import Stage as AbdomenStage
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.illustration import Illustration, Labels, LabelText, Output
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.outputs import leaders, line_art, strokes, svg_writer
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.volume.pipeline import prepare_volume

SVG = "{http://www.w3.org/2000/svg}"
INK = "{http://www.inkscape.org/namespaces/inkscape}"


@pytest.fixture(scope="module")
def abdomen(tmp_path_factory):
    d = tmp_path_factory.mktemp("labels")
    return prepare_volume(CT, ImportSettings(), d / "cache", labels=SEG)


def _labels(svg):
    """[(text, anchor (x, y), port (x, y), text box)] of the SVG's labels layer, in render pixels."""
    root = ET.parse(svg).getroot()
    layer = root.find(f"{SVG}g[@id='labels']")
    assert layer is not None and layer.get(INK + "groupmode") == "layer" and layer.get(INK + "label") == "labels"
    out = []
    for g in layer:
        d = g.find(f"{SVG}path").get("d").replace("M", "").replace("L", "").split()
        (ax, ay), (px, py) = (tuple(map(float, p.split(","))) for p in d)
        text = g.find(f"{SVG}text")
        size = float(text.get("font-size"))
        width = leaders.font(size).getlength(text.text)
        x = float(text.get("x"))
        x0 = x - width if text.get("text-anchor") == "end" else x
        out.append((text.text, (ax, ay), (px, py), (x0, py - size / 2, x0 + width, py + size / 2)))
    return root, out


def _check_layout(labels, subject_cols):
    import shapely

    for (_, a1, p1, _), (_, a2, p2, _) in itertools.combinations(labels, 2):
        assert not shapely.LineString([a1, p1]).intersects(shapely.LineString([a2, p2])), "leader lines cross"
    for (t1, _, _, b1), (t2, _, _, b2) in itertools.combinations(labels, 2):
        assert not (b1[0] < b2[2] and b2[0] < b1[2] and b1[1] < b2[3] and b2[1] < b1[3]), (t1, t2, "overlap")
    for text, _, _, (x0, _, x1, _) in labels:
        assert x1 <= subject_cols[0] or x0 >= subject_cols[-1] + 1, f"{text} over the subject"


def _empty(scene, name, location):
    ob = bpy.data.objects.new(name, None)
    scene.collection.objects.link(ob)
    ob.location = location
    return ob


def test_the_phantoms_levels_and_a_placed_empty_are_named_where_they_show(phantom, tmp_path):  # noqa: F811
    st = Stage(phantom, tmp_path)
    _empty(st.scene, "label: Bone centre", st.world(BONE_CENTRE))
    _empty(st.scene, "label: Nowhere", st.world((32.0, 32.0, 64.0)))  # between the spheres: over nothing
    look = _look(st.meta)
    out = Output(
        size=[256, 128],
        svg=True,
        dpi=96.0,
        labels=Labels(enabled=True, font_size=7.0, items=[LabelText("skin", text="Soft tissue")]),
    )
    plain = tmp_path / "plain.png"
    px, svg, _ = _export(st, look, tmp_path, "front", out=out, keep=plain)
    root, labels = _labels(svg)
    assert sorted(t for t, *_ in labels) == ["Bone centre", "Soft tissue", "bone"]
    anchors = {t: a for t, a, *_ in labels}
    col, row, rad = st.disc(BONE_CENTRE)
    scol, srow, srad = st.disc(SOFT_CENTRE)
    assert np.hypot(anchors["bone"][0] - col, anchors["bone"][1] - row) < 0.8 * rad, "on the bone's pixels"
    # the skin level shows as the soft sphere's shell (its rim, where rays cross most of it): on the disc
    assert np.hypot(anchors["Soft tissue"][0] - scol, anchors["Soft tissue"][1] - srow) < srad - 2
    assert np.hypot(anchors["Bone centre"][0] - col, anchors["Bone centre"][1] - row) < 2.0, "where it projects"
    raster = np.asarray(Image.open(plain).convert("RGBA"))
    cols = np.nonzero((raster[..., 3] > 12).any(axis=0))[0]
    _check_layout(labels, cols)
    # the PNG: widened as the SVG is, the render unchanged in it, the text drawn where the SVG has it
    left = -float(root.get("viewBox").split()[0])
    assert px.shape[1] == int(root.get("width")) and px.shape[0] == 128
    inside = px[:, int(left) : int(left) + 256]
    changed = np.abs(inside.astype(int) - raster.astype(int)).max(axis=2) > 40
    assert changed.mean() < 0.05, "the labels are beside the subject, the render as it was"
    for text, _, _, (x0, y0, x1, y1) in labels:
        box = px[int(y0) : int(y1) + 1, int(x0 + left) : int(x1 + left) + 1]
        assert (box[..., 3] > 128).any() and (box[..., :3].mean(axis=2) < 80).any(), f"{text} drawn in the PNG"
    if shutil.which("inkscape"):
        listed = subprocess.run(
            ["inkscape", "--query-all", str(svg)],
            capture_output=True,
            text=True,
            timeout=120,
            env=inkscape_env(tmp_path),
        ).stdout
        ids = {line.split(",")[0] for line in listed.splitlines()}
        assert {"labels", "label-0", "level-bone-lines"} <= ids, sorted(ids)[:20]


def test_a_level_hidden_behind_an_opaque_nearer_one_is_not_named(phantom, tmp_path):  # noqa: F811
    """From the patient's left the opaque soft sphere hides the bone sphere: only the soft tissue is named
    (here without an SVG: the labels' own coverage renders, at half the size)."""
    st = Stage(phantom, tmp_path)
    st.camera = camera_mod.frame_camera(st.scene, st.obj, "LEFT")
    out = Output(size=[256, 128], svg=False, dpi=96.0, labels=Labels(enabled=True, font_size=7.0))
    px, svg, lay = _export(st, _look(st.meta, opaque=True), tmp_path, "left", out=out)
    assert svg is None and [lab.text for lab in lay.labels] == ["skin"]
    x, y = lay.labels[0].anchor
    assert px[int(y), int(x) + lay.left, 3] > 200, "anchored on the sphere"
    assert px.shape[1] == 256 + lay.left + lay.right


def test_the_abdomens_organs_are_named_on_their_visible_pixels(abdomen, tmp_path):
    look = Look.from_dict(
        {
            "levels": [
                {
                    "name": "organs",
                    "labels": "liver | spleen | kidney_*",
                    "own_colour": True,
                    "colour": [0.7, 0.3, 0.25],
                    "opacity": 1.0,
                    "shading": "PHONG",
                }
            ],
            "transfer_function": {"skin": {"opacity": 0.0}},
        }
    ).validate()
    st = AbdomenStage(abdomen, tmp_path, look, size=160)
    png = tmp_path / "organs.png"
    raster = st.render(look)
    Image.fromarray(raster.astype(np.uint8)).save(png)
    ill = Illustration(
        "", look=look, output=Output(size=[160, 160], svg=True, dpi=72.0, labels=Labels(enabled=True, font_size=6.0))
    )
    svg = line_art.export_svg(st.scene, st.obj, ill, str(tmp_path / "organs.svg"), str(png))
    root, labels = _labels(svg)
    names = [t for t, *_ in labels]
    print("abdomen labels:", names)
    assert {"liver", "spleen"} <= set(names), names
    from npr_anatomy_addon.scene.scan_object import scan_info

    known = {n.replace("_", " ") for n in scan_info(st.obj).label_names.values()} | {lv.name for lv in look.levels}
    assert set(names) <= known, set(names) - known
    cols = np.nonzero((raster[..., 3] > 12).any(axis=0))[0]
    _check_layout(labels, cols)
    anchors = {t: a for t, a, *_ in labels}
    for organ in ("liver", "spleen"):
        alone = st.render(only(look, organ))[..., 3] > 128
        x, y = anchors[organ]
        assert alone[int(y), int(x)], f"the {organ}'s anchor is on the {organ}'s pixels"
        # away from its edges: every pixel within 2 px of the anchor shows it too
        assert alone[int(y) - 2 : int(y) + 3, int(x) - 2 : int(x) + 3].all(), organ


def test_the_panel_edits_the_labels_as_the_look_file_does(panel_scan):
    """The Render panel's Labels: on, side, size and a row per structure; Add Label Texts lists the
    scan's levels (no label map here); what the rows say is what ``props.read_illustration`` gives a render."""
    from support import layout_check

    from npr_anatomy_addon.ui import panels, props

    p = panel_scan.npr_anatomy
    p.output.labels.enabled = True
    assert bpy.ops.npr_anatomy.label_text_add() == {"FINISHED"}
    names = [it.name for it in p.output.labels.items]
    assert names == [lv.name for lv in p.look.levels], names
    p.output.labels.items[0].text = "Skull"
    p.output.labels.items[0].side = "LEFT"
    p.output.labels.items[1].show = False
    drawn = layout_check.draw(panels.NPR_ANATOMY_PT_render, bpy.context)
    assert {"enabled", "side", "font_size", "show", "name", "text", "svg"} <= drawn.props_drawn()
    assert not drawn.untold(), "every label control has a tooltip"
    labels = props.read_illustration(panel_scan).output.labels
    assert labels.enabled and (labels.items[0].text, labels.items[0].side) == ("Skull", "LEFT")
    assert not labels.items[1].show
    assert bpy.ops.npr_anatomy.label_text_remove(index=1) == {"FINISHED"}
    assert [it.name for it in p.output.labels.items] == names[:1]


def test_the_svg_strokes_regions_and_labels_layer_as_written(tmp_path):
    """Strokes without fill, round, at their width (varying: in runs of their own width); regions optional
    and translucent as the level shows; the labels layer of editable text and leader paths, the canvas
    widened for its columns."""
    svg_ns, ink = "{http://www.w3.org/2000/svg}", "{http://www.inkscape.org/namespaces/inkscape}"
    pts = np.stack([np.linspace(10, 90, 9), np.full(9, 50.0)], axis=1)
    stroke = strokes.Stroke(pts, np.array([1.0] * 4 + [3.0] * 5))
    art = line_art.LevelArt(
        "bone",
        (0.9, 0.9, 0.8),
        (0.1, 0.05, 0.05),
        opacity=0.4,
        regions=[(np.array([[5.0, 5], [95, 5], [95, 95], [5, 95]]), [])],
        lines=[stroke],
    )
    subject = np.zeros((100, 100), bool)
    subject[5:95, 5:95] = True
    lay = leaders.place([leaders.Label("liver", "Liver", (30.0, 40.0), 100.0)], subject, 10.0)
    path = svg_writer.write_svg(str(tmp_path / "a.svg"), (100, 100), [art], varying=True, labels=lay)
    root = ET.parse(path).getroot()
    assert root.get("viewBox") == f"{-lay.left} 0 {lay.left + 100 + lay.right} 100" and lay.left > 0
    lines = root.find(f".//{svg_ns}g[@id='level-bone-lines']")
    assert lines.get("fill") == "none" and lines.get("stroke-linecap") == "round"
    runs = [float(p.get("stroke-width")) for p in lines.iter(f"{svg_ns}path")]
    assert len(runs) == 2 and runs[0] < 1.5 and runs[1] > 2.5, runs
    assert root.find(f".//{svg_ns}g[@id='level-bone-regions']").get("fill-opacity") == "0.4"
    labels = root.find(f"{svg_ns}g[@id='labels']")
    assert labels.get(ink + "groupmode") == "layer"
    assert [t.text for t in labels.iter(f"{svg_ns}text")] == ["Liver"]
    assert labels.find(f".//{svg_ns}text").get("text-anchor") == "end", "a left column, right-aligned"
    plain = ET.parse(svg_writer.write_svg(str(tmp_path / "b.svg"), (100, 100), [art], regions=False)).getroot()
    assert plain.find(f".//{svg_ns}g[@id='level-bone-regions']") is None
    assert [p.get("stroke-width") for p in plain.iter(f"{svg_ns}path")] == ["3.00"], "one stroke, its median width"
    assert plain.get("viewBox") == "0 0 100 100"
