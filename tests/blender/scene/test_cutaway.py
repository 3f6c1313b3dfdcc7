# SPDX-License-Identifier: GPL-3.0-or-later
"""Cutaways: an empty cuts the head open. The context (skin) goes on the empty's +Z side and the focus
(skull) stays whole, pixel for pixel as in a render without the skin; moving or keyframing the empty
moves the cut; ALL cuts the focus too; a box cuts its inside only."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from PIL import Image
from support.paths import HEAD_SMALL

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.model import Look, LookError
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume.pipeline import prepare_volume

SIZE = 96


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    return prepare_volume(HEAD_SMALL, ImportSettings(), tmp_path_factory.mktemp("cache"))


class Stage:
    def __init__(self, prepared, tmp_path):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = bpy.context.scene
        self.obj = scan_object.create_scan_object(prepared)
        self.scene.render.resolution_x = self.scene.render.resolution_y = SIZE
        camera_mod.frame_camera(self.scene, self.obj, "ANTERIOR")
        self.cutter = bpy.data.objects.new("Cutter", None)
        self.scene.collection.objects.link(self.cutter)
        self.cutter.rotation_euler = (0.0, math.radians(90.0), 0.0)  # +Z -> world +X: the patient's left
        self.tmp, self.count = tmp_path, 0

    def render(self, look):
        scan_object.apply_look(self.obj, look)
        render_mod.configure_render(self.scene, self.obj, "DRAFT", "CYCLES", look)
        self.count += 1
        path = self.tmp / f"r{self.count}.png"
        render_mod.render_to_file(self.scene, str(path))
        return np.asarray(Image.open(path).convert("RGBA")).astype(int)


def _look(cut=True, cuts="CONTEXT", shape="PLANE", skin=True):
    look = Look()
    # undenoised: what is compared is each pixel's own samples (a denoiser mixes in its neighbours')
    look.render.denoise = False
    look.cutaway.enabled, look.cutaway.cutter, look.cutaway.cuts, look.cutaway.shape = cut, "Cutter", cuts, shape
    if not skin:
        look.transfer_function.skin.opacity = 0.0
    return look.validate()


def test_a_plane_cuts_the_context_away_on_one_side_and_keeps_the_focus(head, tmp_path):
    st = Stage(head, tmp_path)
    whole, focus_only, cut = st.render(_look(cut=False)), st.render(_look(cut=False, skin=False)), st.render(_look())
    # the anterior view: the patient's left (+X, the cut side) is the image's right half
    left, right = slice(0, SIZE // 2 - 3), slice(SIZE // 2 + 3, SIZE)
    assert np.abs(cut[:, right] - focus_only[:, right]).max() <= 1, "the cut side shows the focus as if alone"
    assert np.abs(cut[:, left] - whole[:, left]).max() <= 1, "the other side is untouched"
    assert np.abs(whole[:, right] - focus_only[:, right]).max() > 40, "(the skin was visible there)"
    # moving the empty moves the cut: to the patient's right, the skin goes from most of the face
    st.cutter.location.x = -0.04
    moved = st.render(_look())
    assert np.abs(moved[:, left] - whole[:, left]).max() > 40
    # keyframed: two frames, two cuts
    st.cutter.location.x = 0.0
    st.cutter.keyframe_insert("location", frame=1)
    st.cutter.location.x = 1.0  # beyond the head: nothing cut
    st.cutter.keyframe_insert("location", frame=10)
    st.scene.frame_set(10)
    at10 = st.render(_look())
    st.scene.frame_set(1)
    at1 = st.render(_look())
    assert np.abs(at10 - whole).max() <= 1 and np.abs(at1[:, right] - focus_only[:, right]).max() <= 1


def test_all_cuts_the_focus_too_and_a_box_cuts_its_inside(head, tmp_path):
    st = Stage(head, tmp_path)
    section = st.render(_look(cuts="ALL"))
    assert section[:, SIZE // 2 + 3 :, 3].max() <= 1, "a section: nothing on the cut side"
    whole = st.render(_look(cut=False))
    st.cutter.rotation_euler = (0.0, 0.0, 0.0)
    st.cutter.empty_display_size = 0.03  # a 6 cm cube at the head's centre
    st.cutter.location.y = -0.09  # at the face (Blender -Y is anterior): it opens the face
    box = st.render(_look(shape="BOX", cuts="ALL"))
    c = SIZE // 2
    assert np.abs(box[c - 4 : c + 4, c - 4 : c + 4, :3] - whole[c - 4 : c + 4, c - 4 : c + 4, :3]).max() > 20, (
        "inside the box's outline: what lies behind the cut face shows"
    )
    assert np.abs(box[:8] - whole[:8]).max() <= 1 and np.abs(box[-8:] - whole[-8:]).max() <= 1, (
        "outside the box: untouched"
    )


def test_a_missing_cutter_is_named(head, tmp_path):
    st = Stage(head, tmp_path)
    look = _look()
    look.cutaway.cutter = "Nope"
    with pytest.raises(LookError, match="no object named 'Nope'"):
        scan_object.apply_look(st.obj, look)


def test_a_look_file_cuts_without_a_cutter_object(tmp_path, capsys):
    """On the command line there is no empty to name: the look's position and direction make one,
    parented to the scan (the same render as the panel's, and a config round trip)."""
    from npr_anatomy_addon.__main__ import main
    from npr_anatomy_addon.look import config_files as config

    plain, cut = tmp_path / "plain.toml", tmp_path / "cut.toml"
    plain.write_text("[look.transfer_function.skin]\nopacity = 0.3\n[look.render]\ndenoise = false\n")
    cut.write_text(
        plain.read_text() + '[look.cutaway]\nenabled = true\ndirection = "LEFT"\nposition = [5.0, 0.0, 0.0]\n'
    )
    ill = config.load(cut, need_scan=False)
    assert ill.look.cutaway.enabled and ill.look.cutaway.position == (5.0, 0.0, 0.0)
    images = {}
    for cfg in (plain, cut):
        out = tmp_path / f"{cfg.stem}.png"
        assert (
            main(
                [
                    "render",
                    str(cfg),
                    "--scan",
                    HEAD_SMALL,
                    "--size",
                    f"{SIZE}x{SIZE}",
                    "--quality",
                    "DRAFT",
                    "--output",
                    str(out),
                    "--cache-dir",
                    str(tmp_path / "c"),
                ]
            )
            == 0
        ), capsys.readouterr().err
        images[cfg.stem] = np.asarray(Image.open(out).convert("RGBA")).astype(int)
    assert bpy.data.objects["headsq Cutter"].parent == bpy.data.objects["headsq"]
    left, right = slice(0, SIZE // 2 - 3), slice(SIZE // 2 + 8, SIZE)
    assert np.abs(images["cut"][:, left] - images["plain"][:, left]).max() <= 1
    assert np.abs(images["cut"][:, right] - images["plain"][:, right]).max() > 40


def test_eevee_cuts_too_and_the_exr_layers_are_cut_alike(tmp_path, capsys):
    """EEVEE (headless, llvmpipe) renders the same cut; the EXR's context layer is empty on the cut
    side and its focus layer whole, as the beauty."""
    from npr_anatomy_addon.__main__ import main
    from npr_anatomy_addon.outputs import exr_layers

    base = "[look.transfer_function.skin]\nopacity = 0.3\n"
    cut = base + '[look.cutaway]\nenabled = true\ndirection = "LEFT"\n'
    images = {}
    for name, text in (("plain", base), ("cut", cut)):
        cfg = tmp_path / f"{name}.toml"
        cfg.write_text(text)
        out = tmp_path / f"{name}.png"
        args = [
            "render",
            str(cfg),
            "--scan",
            HEAD_SMALL,
            "--size",
            f"{SIZE}x{SIZE}",
            "--quality",
            "DRAFT",
            "--engine",
            "EEVEE",
            "--output",
            str(out),
            "--cache-dir",
            str(tmp_path / "c"),
        ]
        assert main(args + (["--exr"] if name == "cut" else [])) == 0, capsys.readouterr().err
        images[name] = np.asarray(Image.open(out).convert("RGBA")).astype(int)
    left, right = slice(0, SIZE // 2 - 6), slice(SIZE // 2 + 8, SIZE)
    assert np.abs(images["cut"][:, left] - images["plain"][:, left]).mean() < 1.0
    assert np.abs(images["cut"][:, right] - images["plain"][:, right]).mean() > 5.0
    layers, _ = exr_layers.read_multilayer_exr(str(tmp_path / "cut.exr"))
    context, focus = layers["context"][..., 3], layers["focus"][..., 3]
    assert context[:, right].max() < 0.02, "the context layer is cut"
    assert context[:, left].max() > 0.5 and focus[:, right].max() > 0.5, "what stays is there"
