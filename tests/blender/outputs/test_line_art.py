# SPDX-License-Identifier: GPL-3.0-or-later
"""Line art: the layered SVG of each level's regions and outlines, checked on renders of the
phantom: it parses, its viewBox is the render's size, one named layer per level, its outlines lie on the
raster's edges, and a nearer opaque level hides what is behind it."""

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


def _export(st, look, tmp_path, name, raster=False):
    """Render the illustration as the CLI does and write its SVG; (PNG pixels, SVG path)."""
    ill = Illustration("", look=look, output=Output(size=[256, 128], svg=True, svg_raster=raster))
    png = tmp_path / f"{name}.png"
    scan_object.apply_look(st.obj, look)
    render_mod.configure_render(st.scene, st.obj, "FINAL", "CYCLES", look)
    st.scene.render.resolution_x, st.scene.render.resolution_y = 256, 128
    render_mod.render_to_file(st.scene, str(png))
    svg = line_art.export_svg(st.scene, st.obj, ill, str(tmp_path / f"{name}.svg"), str(png))
    return np.asarray(Image.open(png).convert("RGBA")), svg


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
    return sitk.GetArrayFromImage(sitk.SignedMaurerDistanceMap(img, insideIsPositive=False, squaredDistance=False,
                                                               useImageSpacing=False))


def test_svg_has_a_layer_per_level_and_its_outlines_lie_on_the_raster_edges(phantom, tmp_path):
    st = Stage(phantom, tmp_path)
    look = _look(st.meta)
    px, svg = _export(st, look, tmp_path, "front", raster=True)
    root, layers = _layers(svg)
    assert root.get("viewBox") == "0 0 256 128" and root.get("width") == "256"
    assert list(layers) == ["raster", "skin", "bone"], "raster at the bottom, the focus level on top"
    for name in ("bone", "skin"):
        assert layers[name].find(f"{SVG}g[@id='level-{name}-regions']/{SVG}path") is not None
    bone_lines = root.find(f".//{SVG}g[@id='level-bone-outlines']")
    assert bone_lines is not None and len(bone_lines) >= 1
    assert all(p.get("d").startswith("M ") and " C " in p.get("d") for p in bone_lines), "smooth curves"
    col, _, rad = st.disc(BONE_CENTRE)
    # the regions: the bone's filled area is where the raster shows the bone sphere
    region = _raster(_only(root, "level-bone-regions"), (256, 128))[..., 3] > 128
    bone_px = (px[..., 3] > 128) & (np.arange(256)[None, :] < col + 1.3 * rad)
    iou = (region & bone_px).sum() / (region | bone_px).sum()
    assert iou > 0.9, iou
    assert root.find(f"{SVG}g[@id='raster']/{SVG}image") is not None
    # the outlines (the contour lines, the silhouette's among them): where the raster draws the bone's
    # contour (its dark pixels), and along the sphere's edge
    drawn = _raster(_only(root, "level-bone-outlines"), (256, 128))[..., 3] > 128
    from support.stage import lum
    dark = (lum(px) < 0.25) & (px[..., 3] > 128) & bone_px
    edge = _edges(px[..., 3] > 128) & bone_px
    assert drawn.sum() > 50 and dark.sum() > 50
    on = _distance_to(dark)[drawn] <= 1.5
    assert on.mean() >= 0.9, f"{on.mean():.1%} of the outlines' pixels lie within 1.5 px of the raster's lines"
    covered = _distance_to(drawn)[dark] <= 1.5
    assert covered.mean() >= 0.8, f"{covered.mean():.1%} of the raster's contour is drawn"
    along = _distance_to(drawn)[edge] <= 2.0
    assert along.mean() >= 0.9, f"the silhouette: {along.mean():.1%} of the sphere's edge has its outline"


def test_a_nearer_opaque_level_hides_the_lines_and_regions_behind_it(phantom, tmp_path):
    """Seen from the patient's left the opaque soft-tissue sphere stands in front of the bone sphere: the
    bone layer is empty; from the front both are drawn."""
    st = Stage(phantom, tmp_path)
    st.camera = camera_mod.frame_camera(st.scene, st.obj, "LEFT")
    _, svg = _export(st, _look(st.meta, opaque=True), tmp_path, "left")
    root, layers = _layers(svg)
    assert list(layers) == ["skin", "bone"]
    assert not layers["bone"].findall(f".//{SVG}path"), "the bone is hidden behind the soft sphere"
    assert layers["skin"].findall(f".//{SVG}path")


@pytest.mark.skipif(not (shutil.which("chromium-headless-shell") or shutil.which("chromium")),
                    reason="no headless Chromium (Debian: chromium-headless-shell)")
def test_the_svg_opens_in_a_real_browser_as_cairosvg_draws_it(phantom, tmp_path):
    st = Stage(phantom, tmp_path)
    _, svg = _export(st, _look(st.meta), tmp_path, "browser")
    exe = shutil.which("chromium-headless-shell") or shutil.which("chromium")
    shot = tmp_path / "chromium.png"
    subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--default-background-color=00000000", f"--screenshot={shot}", "--window-size=256,128",
                    f"file://{svg}"], check=True, capture_output=True, timeout=120)
    browser = np.asarray(Image.open(shot).convert("RGBA")).astype(float)
    cairo = _raster(open(svg).read(), (256, 128)).astype(float)
    assert browser.shape == cairo.shape
    drawn_b, drawn_c = browser[..., 3] > 128, cairo[..., 3] > 128
    assert (drawn_b & drawn_c).sum() / (drawn_b | drawn_c).sum() > 0.97, "the same shapes"
    both = drawn_b & drawn_c
    assert np.abs(browser[both, :3] - cairo[both, :3]).mean() < 4, "the same colours"


def test_cli_svg_and_config_switch_write_the_line_art(tmp_path):
    """``render --svg`` and ``[output] svg = true`` write NAME.svg beside NAME.png (turntables: one per
    frame), and the CT head's outline layers stay editable: path and node counts printed."""
    from support.paths import HEAD_SMALL

    from npr_anatomy_addon.__main__ import main

    look = tmp_path / "look.toml"
    look.write_text("[output]\nsize = [96, 96]\nsvg = true\nturntable = 2\npreview = false\n"
                    "[look.render]\nquality = \"DRAFT\"\n")
    assert main(["render", str(look), "--scan", HEAD_SMALL, "--output", str(tmp_path / "spin.png"),
                 "--cache-dir", str(tmp_path / "c")]) == 0
    assert sorted(p.name for p in tmp_path.glob("spin_*")) == ["spin_0001.png", "spin_0001.svg", "spin_0002.png",
                                                              "spin_0002.svg"]
    plain = tmp_path / "plain.toml"
    plain.write_text("[output]\nsize = [128, 128]\n[look.render]\nquality = \"DRAFT\"\n")
    assert main(["render", str(plain), "--scan", HEAD_SMALL, "--output", str(tmp_path / "head.png"), "--svg",
                 "--cache-dir", str(tmp_path / "c")]) == 0
    root = ET.parse(tmp_path / "head.svg").getroot()
    paths = root.findall(f".//{SVG}path")
    nodes = sum(p.get("d").count(" C ") + 1 for p in paths)
    print(f"CT head 128²: {len(paths)} paths, {nodes} nodes")
    assert 2 <= len(paths) < 2000
    # on the CT head too, the bone's outlines (its contour lines) lie where the raster shows lines or
    # edges over the skull: its dark pixels (below half its bright tissue's lightness) or its strongest
    # fifth of colour gradients
    from support.stage import lum, srgb_to_linear

    px = np.asarray(Image.open(tmp_path / "head.png").convert("RGBA"))
    drawn = _raster(_only(root, "level-bone-outlines"), (128, 128))[..., 3] > 128
    light = lum(px)
    dark = (light < 0.5 * np.percentile(light[px[..., 3] > 200], 90)) & (px[..., 3] > 128)
    grey = (srgb_to_linear(px[..., :3]) * (px[..., 3:] / 255.0)).mean(axis=2)
    grad = sitk.GetArrayFromImage(sitk.GradientMagnitudeRecursiveGaussian(sitk.GetImageFromArray(grey), 0.7))
    shown = dark | (grad > np.percentile(grad[px[..., 3] > 50], 80))
    dist = _distance_to(shown)
    on = (dist[drawn] <= 1.5).mean()
    shifted = (dist[np.roll(drawn, (4, 4), axis=(0, 1))] <= 1.5).mean()   # the same lines 4 px off: a control
    print(f"CT head: {on:.1%} of {drawn.sum()} line pixels within 1.5 px of the raster's lines and edges "
          f"(shifted 4 px: {shifted:.1%})")
    assert drawn.sum() > 50 and on >= 0.9 and on > shifted + 0.15
