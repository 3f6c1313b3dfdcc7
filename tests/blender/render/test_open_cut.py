# SPDX-License-Identifier: GPL-3.0-or-later
"""Where a scan's field of view cuts through tissue, the cut is drawn as an open section, not as a line:
the phantom cut through the middle of its bone sphere, seen face-on (from the patient's right, the cut
towards the camera) and edge-on (from the front), in the default look (bone with contours); edge-on, the
pixels along the cut are those of the uncut phantom there (same camera, same place), within the noise."""

from __future__ import annotations

import numpy as np
import pytest
import SimpleITK as sitk
from PIL import Image
from support.phantom import BONE_CENTRE, write_phantom

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume import pipeline

SIZE = 96
DARK = 0.6  # luminance (0..1, on white) below which a pixel reads as a line: the contours are about 0.3
# along the cut, edge-on, a row's luminance may differ from the uncut phantom's by this much (the renders'
# noise: inside the tissue they differ by 2/255 at most; the density ramp past the box's last voxels and
# two layers of normals facing the viewer made a band 5.8/255 darker on average, 22/255 on some rows)
BAND = 10.0 / 255.0
BAND_MEAN = 3.5 / 255.0


@pytest.fixture(scope="module")
def cut_views(tmp_path_factory):
    import bpy

    tmp = tmp_path_factory.mktemp("cut")
    cut = int(BONE_CENTRE[2])  # x from the bone sphere's middle: the box's right face cuts it in half
    full = write_phantom(tmp / "phantom.mha")
    sitk.WriteImage(sitk.ReadImage(full)[cut:, :, :], str(tmp / "cut.mha"))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    settings = ImportSettings(keep_origin=True)  # both in patient space: the uncut one where the cut one is
    objs = {
        name: scan_object.create_scan_object(pipeline.prepare_volume(path, settings, cache_dir=str(tmp / "c")))
        for name, path in (("cut", str(tmp / "cut.mha")), ("uncut", full))
    }
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    look = Look()
    render_mod.configure_render(scene, objs["cut"], "DRAFT", "CYCLES", look)
    scene.render.film_transparent = True
    views = {}
    for view, shown in (("RIGHT", "cut"), ("ANTERIOR", "cut"), ("ANTERIOR", "uncut")):
        if shown == "cut":
            camera_mod.frame_camera(scene, objs["cut"], view)
        for name, obj in objs.items():
            obj.hide_render = name != shown
        render_mod.render_to_file(scene, str(tmp / f"{view}-{shown}.png"))
        views[view if shown == "cut" else f"{view} uncut"] = np.asarray(
            Image.open(tmp / f"{view}-{shown}.png").convert("RGBA")
        )
    yield views
    bpy.ops.wm.read_factory_settings(use_empty=True)


def _luminance(rgba):
    px = rgba.astype(np.float64) / 255.0
    on_white = px[..., :3] * px[..., 3:] + (1.0 - px[..., 3:])
    return on_white @ np.array([0.2126, 0.7152, 0.0722]), px[..., 3]


def test_the_cut_seen_face_on_is_a_clean_section(cut_views):
    """The half sphere's cut face: light bone all over, no contour rings or dark patches inside (what the
    normals of the tissue beneath the cut drew before: the uniform inside's, none, read as a contour)."""
    lum, alpha = _luminance(cut_views["RIGHT"])
    disc = alpha > 0.5
    rows, cols = np.nonzero(disc)
    radius = np.sqrt(disc.sum() / np.pi)
    yy, xx = np.mgrid[0:SIZE, 0:SIZE]
    inner = np.hypot(yy - rows.mean(), xx - cols.mean()) < 0.8 * radius
    assert radius > 10 and inner.sum() > 100
    assert lum[inner].min() > DARK, lum[inner].min()


def test_the_cut_seen_edge_on_has_no_line(cut_views):
    """From the front, the cut is the half sphere's straight side: no dark column along it."""
    lum, alpha = _luminance(cut_views["ANTERIOR"])
    cols = np.nonzero((alpha > 0.5).any(axis=0))[0]
    rows = np.nonzero(alpha[:, cols].max(axis=1) > 0.5)[0]
    middle = rows[len(rows) // 4 : -len(rows) // 4]  # away from the silhouette's top and bottom, where it is drawn
    # the cut is the side of the picture the patient's right is on: the image's left
    edge = lum[np.ix_(middle, cols[:3])]
    assert edge.min() > DARK, edge.min()


def test_the_cut_seen_edge_on_is_the_tissue_not_a_band(cut_views):
    """From the front, the pixels along the cut (the first two the cut phantom covers on each row) are those
    the uncut phantom shows there: no band drawn darker or lighter than the tissue along the field of view's
    face, where the renderer's ramp from the last voxels to empty space and the normals cleared at the face
    drew one (5.8/255 darker on average; 22/255 on some rows)."""
    lum, alpha = _luminance(cut_views["ANTERIOR"])
    uncut, _ = _luminance(cut_views["ANTERIOR uncut"])
    rows = np.nonzero(alpha.max(axis=1) > 0.5)[0]
    band, inside = [], []
    for r in rows[len(rows) // 4 : -len(rows) // 4]:  # away from the silhouette's top and bottom
        c = int(np.nonzero(alpha[r] > 0.9)[0][0])  # the cut's first covered pixel (the image's left)
        band.append(float(np.mean(lum[r, c : c + 2] - uncut[r, c : c + 2])))
        inside.append(float(np.abs(lum[r, c + 4 : c + 12] - uncut[r, c + 4 : c + 12]).max()))
    assert max(inside) < 3.0 / 255.0, max(inside)  # beside the cut the two renders agree
    assert np.abs(band).max() < BAND, np.round(np.array(band) * 255)
    assert abs(float(np.mean(band))) < BAND_MEAN, np.mean(band) * 255
