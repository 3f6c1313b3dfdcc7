# SPDX-License-Identifier: GPL-3.0-or-later
"""The camera frames what the look shows: on real renders of the CT head and the labelled abdomen, from
two views each, the subject's bounding box is centred and fills the camera's share of the frame's smaller
side; with labels, the subject leaves their columns free (the canvas is not widened); a camera the user
made stays where it is."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
import SimpleITK as sitk
from PIL import Image
from support.paths import HEAD, shared

from npr_anatomy_addon import api
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.illustration import Camera, Illustration, Labels, Output

SIZE = 96
TOON = "sample_configs/toon_bone.toml"
LIVER = "sample_configs/ct_labels_liver_focus.toml"


def subject_box(png: str) -> tuple:
    """(x0, y0, x1, y1) of the drawn pixels, without specks (parts under 1% of the largest part's pixels)."""
    with Image.open(png) as im:
        mask = (np.asarray(im.convert("RGBA"))[..., 3] > 12).astype(np.uint8)
    parts = sitk.GetArrayFromImage(
        sitk.RelabelComponent(sitk.ConnectedComponent(sitk.GetImageFromArray(mask)), sortByObjectSize=True)
    )
    sizes = np.bincount(parts.ravel())[1:]
    keep = np.isin(parts, 1 + np.nonzero(sizes >= 0.01 * sizes.max())[0])
    ys, xs = np.nonzero(keep)
    return xs.min(), ys.min(), xs.max() + 1, ys.max() + 1


def _render(tmp, scan, config, views, labels="", size=(SIZE, SIZE), output=None):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    ill = api.load_look(config)
    obj = api.import_scan(scan, ImportSettings(), labels=labels, look=ill.look, cache_dir=str(tmp / "cache"))
    out = {}
    for view in views:
        made = Illustration(
            scan, ImportSettings(), ill.look, Camera(view=view), output or Output(size=list(size)), labels=labels
        )
        made.look.render.quality = "PREVIEW"
        out[view] = api.render(obj, tmp / f"{view}.png", made)[0]
    return out


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("framing")
    seg = shared("ct_abdomen", "example_seg.nii.gz")
    return {
        "head": _render(tmp / "head", HEAD, TOON, ("ANTERIOR", "LEFT")),
        "abdomen": _render(
            tmp / "abdomen", shared("ct_abdomen", "example_ct.nii.gz"), LIVER, ("ANTERIOR", "RIGHT"), labels=seg
        ),
    }


@pytest.mark.parametrize("scan", ["head", "abdomen"])
def test_the_subject_is_centred_and_fills_nine_tenths_of_the_frame(renders, scan):
    for view, png in renders[scan].items():
        x0, y0, x1, y1 = subject_box(png)
        centre = ((x0 + x1) / 2 / SIZE - 0.5, (y0 + y1) / 2 / SIZE - 0.5)
        fill = max(x1 - x0, y1 - y0) / SIZE
        assert abs(centre[0]) < 0.03 and abs(centre[1]) < 0.03, (scan, view, centre)
        assert 0.86 <= fill <= 0.94, (scan, view, fill)


def test_labels_keep_their_columns_free_and_a_users_camera_stays(tmp_path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    cam = bpy.data.objects.new("My camera", bpy.data.cameras.new("My camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler, cam.data.lens = (1.0, -2.0, 0.5), (1.2, 0.0, 0.3), 35.0
    obj = api.import_scan(HEAD, cache_dir=str(tmp_path / "cache"))
    look = api.load_look(TOON).look
    look.render.quality = "PREVIEW"
    output = Output(size=[240, 120], dpi=72.0, labels=Labels(enabled=True, font_size=7.0))
    made = Illustration(HEAD, ImportSettings(), look, Camera(view="LEFT"), output)
    png = api.render(obj, tmp_path / "labelled.png", made)[0]
    with Image.open(png) as im:
        assert im.size == (240, 120)  # the columns fitted: the canvas was not widened
        rgba = np.asarray(im.convert("RGBA")).astype(int)
    opaque = rgba[..., 3] > 128
    skull = np.nonzero((opaque & (rgba[..., :3].min(axis=2) > 150)).any(axis=0))[0]  # bone is light, ink dark
    ink = np.nonzero((opaque & (rgba[..., :3].max(axis=2) < 110)).any(axis=0))[0]
    assert (ink > skull.max()).any() or (ink < skull.min()).any()  # a label was written beside the subject
    assert tuple(cam.location) == pytest.approx((1.0, -2.0, 0.5)) and cam.data.lens == 35.0
    assert tuple(cam.rotation_euler) == pytest.approx((1.2, 0.0, 0.3))


def test_every_view_preset_and_orbit_centres_the_points_and_a_turntable_keeps_its_distance(tmp_path):
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    from npr_anatomy_addon.render import framing
    from npr_anatomy_addon.scene import camera as camera_mod

    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.resolution_x, sc.render.resolution_y = 160, 120
    look = api.load_look(TOON).look
    obj = api.import_scan(HEAD, look=look, cache_dir=str(tmp_path / "cache"))
    pts = framing.visible_world_points(obj, look)
    for view, az, el in [(v, 0.0, 0.0) for v in camera_mod.VIEWS] + [("ANTERIOR", 30.0, 20.0)]:
        cam = camera_mod.frame_camera(sc, obj, view, azimuth=az, elevation=el, points=pts, fill=0.9)
        sc.view_layers[0].update()
        uv = np.array([tuple(world_to_camera_view(sc, cam, Vector(p)))[:2] for p in pts[::7]])
        x, y = uv[:, 0] * 160, uv[:, 1] * 120
        assert abs((x.min() + x.max()) / 2 - 80) < 1.0 and abs((y.min() + y.max()) / 2 - 60) < 1.0, view
        assert max(x.max() - x.min(), y.max() - y.min()) == pytest.approx(0.9 * 120, abs=1.5), view
    distances = set()
    for az in (0.0, 90.0, 200.0):
        cam = camera_mod.frame_camera(sc, obj, "ANTERIOR", azimuth=az, points=pts, orbit=True)
        distances.add(round((cam.location - Vector(tuple((pts.min(0) + pts.max(0)) / 2))).length, 6))
    assert len(distances) == 1
