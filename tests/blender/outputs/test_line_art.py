# SPDX-License-Identifier: GPL-3.0-or-later
"""Line art: the layered SVG of each level's regions and line strokes, checked on renders of the phantom
and the CT head: it parses, its viewBox is the render's size, one named layer per level, its strokes are
centre lines on the raster's line ridges at their width, long and few, a nearer opaque level hides what
is behind it, and Chromium and Inkscape draw it as Cairo does."""

from __future__ import annotations

import copy
import io
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import SimpleITK as sitk
from PIL import Image
from support.paths import inkscape_env
from support.phantom import BONE_CENTRE, write_phantom
from support.stage import Stage, base_look

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.illustration import Illustration, Output
from npr_anatomy_addon.outputs import line_art
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume.pipeline import prepare_volume

SVG = "{http://www.w3.org/2000/svg}"
INK = "{http://www.inkscape.org/namespaces/inkscape}"


@pytest.fixture(scope="module")
def phantom(tmp_path_factory):
    d = tmp_path_factory.mktemp("phantom")
    return prepare_volume(write_phantom(d / "phantom.mha"), ImportSettings(), d / "cache")


def _look(meta, opaque=False):
    """Phong bone with contours over translucent skin; ``opaque``: the skin peak on the soft sphere's
    40 HU, opaque, so it hides what is behind it (and the bone's own blurred rim)."""
    look = base_look(shading="PHONG", contours=True)
    if not opaque:
        return look
    m = meta["mapping"]
    skin = look.transfer_function.skin
    skin.center, skin.width, skin.opacity = (40.0 - m["low"]) / (m["high"] - m["low"]), 0.08, 1.0
    return look.validate()


def _render(st, ill, png):
    scan_object.apply_look(st.obj, ill.look)
    render_mod.configure_render(st.scene, st.obj, "FINAL", "CYCLES", ill.look)
    st.scene.render.resolution_x, st.scene.render.resolution_y = ill.output.size
    render_mod.render_to_file(st.scene, str(png))


def _export(st, look, tmp_path, name, raster=False, out=None, keep=None):
    """Render the illustration as the CLI does and write its SVG (``out``: the outputs, the SVG, labels);
    (PNG pixels, SVG path, labels layout); ``keep``: a copy of the PNG before any label is drawn."""
    ill = Illustration("", look=look, output=out or Output(size=[256, 128], svg=True, svg_raster=raster))
    png = tmp_path / f"{name}.png"
    _render(st, ill, png)
    if keep:
        shutil.copy(png, keep)
    svg, layout = line_art.export(
        st.scene, st.obj, ill, str(tmp_path / f"{name}.svg") if ill.output.svg else None, str(png)
    )
    return np.asarray(Image.open(png).convert("RGBA")), svg, layout


def _layers(svg):
    root = ET.parse(svg).getroot()
    return root, {g.get(INK + "label"): g for g in root.findall(SVG + "g") if g.get(INK + "groupmode") == "layer"}


def _raster(svg_text, size):
    import cairosvg

    png = cairosvg.svg2png(bytestring=svg_text.encode(), output_width=size[0], output_height=size[1])
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))


def _only(root, keep_id):
    """The SVG text with only the group ``keep_id`` (an outlines or regions group) left drawn."""
    doc = copy.deepcopy(root)
    for layer in list(doc):
        if layer.tag != SVG + "g":
            continue
        for g in list(layer):
            if g.get("id") != keep_id:
                layer.remove(g)
    return ET.tostring(doc, encoding="unicode")


def _edges(mask):
    """Pixels of a boolean mask with a 4-neighbour outside it (its boundary)."""
    m = np.pad(mask, 1)
    inner = m[1:-1, 1:-1] & m[:-2, 1:-1] & m[2:, 1:-1] & m[1:-1, :-2] & m[1:-1, 2:]
    return mask & ~inner


def _distance_to(mask):
    img = sitk.GetImageFromArray(mask.astype(np.uint8))
    return sitk.GetArrayFromImage(
        sitk.SignedMaurerDistanceMap(img, insideIsPositive=False, squaredDistance=False, useImageSpacing=False)
    )


def test_svg_has_a_layer_per_level_and_its_outlines_lie_on_the_raster_edges(phantom, tmp_path):
    st = Stage(phantom, tmp_path)
    look = _look(st.meta)
    px, svg, _ = _export(st, look, tmp_path, "front", raster=True)
    root, layers = _layers(svg)
    assert root.get("viewBox") == "0 0 256 128" and root.get("width") == "256"
    assert list(layers) == ["raster", "skin", "bone"], "raster at the bottom, the focus level on top"
    for name in ("bone", "skin"):
        assert layers[name].find(f"{SVG}g[@id='level-{name}-regions']/{SVG}path") is not None
    bone_lines = root.find(f".//{SVG}g[@id='level-bone-lines']")
    assert bone_lines is not None and len(bone_lines) >= 1
    assert bone_lines.get("fill") == "none" and bone_lines.get("stroke-linecap") == "round"
    assert bone_lines.get("stroke-linejoin") == "round" and bone_lines.get("stroke", "").startswith("#")
    assert all(p.get("d").startswith("M ") and " C " in p.get("d") for p in bone_lines), "smooth curves"
    col, row, rad = st.disc(BONE_CENTRE)
    # the regions: the bone's filled area is where the raster shows the bone sphere
    region = _raster(_only(root, "level-bone-regions"), (256, 128))[..., 3] > 128
    bone_px = (px[..., 3] > 128) & (np.arange(256)[None, :] < col + 1.3 * rad)
    iou = (region & bone_px).sum() / (region | bone_px).sum()
    assert iou > 0.9, iou
    assert root.find(f"{SVG}g[@id='raster']/{SVG}image") is not None
    # the strokes' centre lines lie on the ridges of the raster's lines (its dark contour pixels, thinned)
    from support.stage import lum

    dark = (lum(px) < 0.25) & (px[..., 3] > 128) & bone_px
    ridge = sitk.GetArrayFromImage(sitk.BinaryThinning(sitk.GetImageFromArray(dark.astype(np.uint8)))) > 0
    assert dark.sum() > 50 and ridge.sum() > 20
    pts = np.vstack([_along(p.get("d")) for p in bone_lines])
    dist = _distance_to(ridge)
    near = _at(dist, pts) <= 1.0
    assert near.mean() >= 0.9, f"{near.mean():.1%} of the stroke centre lines within 1 px of the raster's ridges"
    # and the ridges are drawn: most ridge pixels have a stroke within 1.5 px
    drawn = np.zeros_like(ridge)
    ij = np.clip(np.floor(pts[:, ::-1]).astype(int), 0, np.array(ridge.shape) - 1)
    drawn[ij[:, 0], ij[:, 1]] = True
    covered = _distance_to(drawn)[ridge] <= 1.5
    assert covered.mean() >= 0.8, f"{covered.mean():.1%} of the raster's line ridges are stroked"
    # the width: the raster's dark line is as wide as the strokes (its area / its ridge length)
    widths = [float(p.get("stroke-width")) for p in bone_lines]
    raster_width = dark.sum() / ridge.sum()
    assert 0.5 * raster_width <= np.median(widths) <= 2.0 * raster_width, (widths, raster_width)
    # chained: the sphere's silhouette (a circle of the disc's radius) is one or two long strokes, not fragments
    lengths = sorted((_length(p.get("d")) for p in bone_lines), reverse=True)
    print(
        f"phantom bone: {len(lengths)} strokes, lengths {[round(v) for v in lengths[:6]]}, "
        f"circumference {2 * np.pi * rad:.0f} px, widths {np.round(widths[:6], 2)}, raster {raster_width:.2f}"
    )
    assert len(bone_lines) <= 12, len(bone_lines)
    assert lengths[0] >= 0.6 * 2 * np.pi * rad, (lengths[:3], 2 * np.pi * rad)
    assert sum(lengths[:2]) >= 0.85 * sum(lengths), "most of the line art is in the two longest strokes"


def _nodes(d):
    """The on-curve points (end points of each command) of a path's data."""
    nums = [
        tuple(map(float, tok.split(",")))
        for tok in d.replace("M", " ").replace("C", " ").replace("L", " ").replace("Z", " ").split()
    ]
    parts, out, k = d.split(), [], 0
    for tok in parts:
        if tok == "C":
            k += 3
            out.append(nums[k - 1])
        elif tok in ("M", "L"):
            k += 1
            out.append(nums[k - 1])
    return np.array(out)


def _along(d, step=0.5):
    """Points every ``step`` px along the polyline through a path's nodes (the curve passes through them)."""
    nodes = _nodes(d)
    out = [nodes[:1]]
    for a, b in zip(nodes[:-1], nodes[1:]):
        n = max(1, int(np.linalg.norm(b - a) / step))
        out.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    return np.vstack(out)


def _length(d):
    nodes = _nodes(d)
    return float(np.linalg.norm(np.diff(nodes, axis=0), axis=1).sum())


def _at(img, pts):
    """``img`` at the pixels holding the points (x, y)."""
    ij = np.clip(np.floor(pts[:, ::-1]).astype(int), 0, np.array(img.shape) - 1)
    return img[ij[:, 0], ij[:, 1]]


def test_a_nearer_opaque_level_hides_the_lines_and_regions_behind_it(phantom, tmp_path):
    """Seen from the patient's left the opaque soft-tissue sphere stands in front of the bone sphere: the
    bone layer is empty; from the front both are drawn."""
    st = Stage(phantom, tmp_path)
    st.camera = camera_mod.frame_camera(st.scene, st.obj, "LEFT")
    _, svg, _ = _export(st, _look(st.meta, opaque=True), tmp_path, "left")
    root, layers = _layers(svg)
    assert list(layers) == ["skin", "bone"]
    assert not layers["bone"].findall(f".//{SVG}path"), "the bone is hidden behind the soft sphere"
    assert layers["skin"].findall(f".//{SVG}path")


@pytest.mark.skipif(
    not (shutil.which("chromium-headless-shell") or shutil.which("chromium")),
    reason="no headless Chromium (Debian: chromium-headless-shell)",
)
def test_the_svg_opens_in_a_real_browser_as_cairosvg_draws_it(phantom, tmp_path):
    st = Stage(phantom, tmp_path)
    _, svg, _ = _export(st, _look(st.meta), tmp_path, "browser")
    exe = shutil.which("chromium-headless-shell") or shutil.which("chromium")
    shot = tmp_path / "chromium.png"
    subprocess.run(
        [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--default-background-color=00000000",
            f"--screenshot={shot}",
            "--window-size=256,128",
            f"--user-data-dir={tmp_path / 'chromium-profile'}",  # not the user's, nor a parallel test's
            f"file://{svg}",
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )
    browser = np.asarray(Image.open(shot).convert("RGBA")).astype(float)
    cairo = _raster(open(svg).read(), (256, 128)).astype(float)
    assert browser.shape == cairo.shape
    drawn_b, drawn_c = browser[..., 3] > 128, cairo[..., 3] > 128
    assert (drawn_b & drawn_c).sum() / (drawn_b | drawn_c).sum() > 0.97, "the same shapes"
    both = drawn_b & drawn_c
    assert np.abs(browser[both, :3] - cairo[both, :3]).mean() < 4, "the same colours"


def _inkscape_png(svg, out, size):
    subprocess.run(
        [
            "inkscape",
            str(svg),
            "--export-type=png",
            f"--export-filename={out}",
            f"--export-width={size[0]}",
            f"--export-height={size[1]}",
        ],
        check=True,
        capture_output=True,
        timeout=180,
        env=inkscape_env(out.parent),
    )
    return np.asarray(Image.open(out).convert("RGBA")).astype(float)


@pytest.mark.skipif(not shutil.which("inkscape"), reason="no Inkscape (Debian: inkscape; tools/setup_system.sh --test)")
def test_inkscape_lists_the_layers_and_draws_the_strokes_on_the_rasters_lines(phantom, tmp_path):
    from support.stage import lum

    st = Stage(phantom, tmp_path)
    px, svg, _ = _export(st, _look(st.meta), tmp_path, "inkscape")
    listed = subprocess.run(
        ["inkscape", "--query-all", str(svg)],
        capture_output=True,
        text=True,
        check=True,
        timeout=180,
        env=inkscape_env(tmp_path),
    ).stdout
    ids = [line.split(",")[0] for line in listed.splitlines()]
    assert {"level-bone", "level-skin", "level-bone-lines", "level-bone-regions", "level-skin-regions"} <= set(ids)
    # Inkscape draws the file as Cairo does
    ink = _inkscape_png(svg, tmp_path / "ink.png", (256, 128))
    cairo = _raster(open(svg).read(), (256, 128)).astype(float)
    drawn_i, drawn_c = ink[..., 3] > 128, cairo[..., 3] > 128
    assert (drawn_i & drawn_c).sum() / (drawn_i | drawn_c).sum() > 0.95, "the same shapes"
    both = drawn_i & drawn_c
    assert np.abs(ink[both, :3] - cairo[both, :3]).mean() < 6, "the same colours"
    # and its strokes alone lie on the raster's lines (its dark contour pixels)
    root = ET.parse(svg).getroot()
    lines_only = tmp_path / "lines.svg"
    lines_only.write_text(_only(root, "level-bone-lines"))
    strokes_px = _inkscape_png(lines_only, tmp_path / "lines.png", (256, 128))[..., 3] > 16
    dark = (lum(px) < 0.25) & (px[..., 3] > 128)
    on = _distance_to(dark)[strokes_px] <= 1.5
    print(f"Inkscape: {on.mean():.1%} of {strokes_px.sum()} stroke pixels within 1.5 px of the raster's lines")
    assert strokes_px.sum() > 100 and on.mean() >= 0.9


def test_cli_svg_and_config_switch_write_the_line_art(tmp_path):
    """``render --svg`` and ``[output] svg = true`` write NAME.svg beside NAME.png (turntables: one per
    frame), and the CT head's outline layers stay editable: path and node counts printed."""
    from support.paths import HEAD_SMALL

    from npr_anatomy_addon.__main__ import main

    look = tmp_path / "look.toml"
    look.write_text(
        '[output]\nsize = [96, 96]\nsvg = true\nturntable = 2\npreview = false\n[look.render]\nquality = "DRAFT"\n'
    )
    assert (
        main(
            [
                "render",
                str(look),
                "--scan",
                HEAD_SMALL,
                "--output",
                str(tmp_path / "spin.png"),
                "--cache-dir",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    assert sorted(p.name for p in tmp_path.glob("spin_*")) == [
        "spin_0001.png",
        "spin_0001.svg",
        "spin_0002.png",
        "spin_0002.svg",
    ]
    plain = tmp_path / "plain.toml"
    plain.write_text('[output]\nsize = [128, 128]\n[look.render]\nquality = "DRAFT"\n')
    assert (
        main(
            [
                "render",
                str(plain),
                "--scan",
                HEAD_SMALL,
                "--output",
                str(tmp_path / "head.png"),
                "--svg",
                "--cache-dir",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    root = ET.parse(tmp_path / "head.svg").getroot()
    paths = root.findall(f".//{SVG}path")
    nodes = sum(p.get("d").count(" C ") + 1 for p in paths)
    print(f"CT head 128²: {len(paths)} paths, {nodes} nodes")
    assert 2 <= len(paths) < 2000
    # on the CT head too, the bone's strokes (its contour lines) lie where the raster shows lines or
    # edges over the skull: its dark pixels (below half its bright tissue's lightness) or its strongest
    # fifth of colour gradients
    from support.stage import lum, srgb_to_linear

    px = np.asarray(Image.open(tmp_path / "head.png").convert("RGBA"))
    drawn = _raster(_only(root, "level-bone-lines"), (128, 128))[..., 3] > 16  # faint strokes too
    light = lum(px)
    dark = (light < 0.5 * np.percentile(light[px[..., 3] > 200], 90)) & (px[..., 3] > 128)
    grey = (srgb_to_linear(px[..., :3]) * (px[..., 3:] / 255.0)).mean(axis=2)
    grad = sitk.GetArrayFromImage(sitk.GradientMagnitudeRecursiveGaussian(sitk.GetImageFromArray(grey), 0.7))
    shown = dark | (grad > np.percentile(grad[px[..., 3] > 50], 80))
    dist = _distance_to(shown)
    on = (dist[drawn] <= 1.5).mean()
    shifted = (dist[np.roll(drawn, (4, 4), axis=(0, 1))] <= 1.5).mean()  # the same lines 4 px off: a control
    print(
        f"CT head: {on:.1%} of {drawn.sum()} line pixels within 1.5 px of the raster's lines and edges "
        f"(shifted 4 px: {shifted:.1%})"
    )
    assert drawn.sum() > 50 and on >= 0.9 and on > shifted + 0.15
    # and the strokes' centre lines themselves
    centre = np.vstack([_along(p.get("d")) for p in root.find(f".//{SVG}g[@id='level-bone-lines']").iter(f"{SVG}path")])
    near = (_at(dist, centre) <= 1.5).mean()
    print(f"CT head: {near:.1%} of the strokes' centre lines within 1.5 px of the raster's lines and edges")
    assert near >= 0.9 and near > (_at(dist, centre + 4.0) <= 1.5).mean() + 0.15
