# SPDX-License-Identifier: GPL-3.0-or-later
"""Outputs for compositing: multilayer EXR layers consistent with the beauty image, turntables,
and the command line inside Blender (``blender -b -P npr_anatomy_addon/blender_cli.py -- ...``)."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from PIL import Image
from support.paths import HEAD_SMALL, ROOT
from support.phantom import write_phantom

from npr_anatomy_addon.core.png_metadata import CONFIG_KEY
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look import illustration
from npr_anatomy_addon.look.model import LookError


def _cli(*args, script=None):
    cmd = [sys.executable, script, "--", *args] if script else [sys.executable, "-m", "npr_anatomy_addon", *args]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)


def _phantom_config(tmp_path, denoise=True, **output):
    scan = write_phantom(tmp_path / "phantom.mha")
    ill = illustration.Illustration(scan)
    ill.look.render.quality = "DRAFT"
    ill.look.render.denoise = denoise
    ill.look.transfer_function.skin.opacity = 0.3  # the soft-tissue sphere reads as context
    ill.output.size = [96, 48]
    for k, v in output.items():
        setattr(ill.output, k, v)
    path = tmp_path / "phantom.toml"
    config.save(ill, path, full=True)  # every setting written out: the tests edit them in the text
    return path


@pytest.fixture(scope="module")
def exr_render(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("exr")
    # undenoised: the EXR's layers are always raw data (they add up to the beauty), and the PNG is then
    # the EXR's beauty (denoised, the PNG is smoothed and the EXR's beauty is rendered again raw)
    cfg = _phantom_config(tmp, denoise=False, exr=True)
    r = _cli("render", str(cfg), "--output", str(tmp / "fig.png"), "--cache-dir", str(tmp / "c"))
    assert r.returncode == 0, r.stderr[-3000:]
    import bpy  # noqa: F401  (OpenImageIO comes with Blender)

    from npr_anatomy_addon.outputs import exr_layers

    layers, header = exr_layers.read_multilayer_exr(str(tmp / "fig.exr"))
    png = np.asarray(Image.open(tmp / "fig.png")).astype(np.float32) / 255.0
    return layers, header, png, cfg


def test_exr_has_every_layer_at_the_image_size(exr_render):
    layers, _, png, _ = exr_render
    assert set(layers) == {"beauty", "focus", "context", "depth", "level_bone", "level_skin"}
    for name in ("beauty", "focus", "context", "level_bone", "level_skin"):
        assert layers[name].shape == png.shape == (48, 96, 4)
    # two levels: the level layers are the focus and context images
    assert np.array_equal(layers["level_bone"], layers["focus"])
    assert np.array_equal(layers["level_skin"], layers["context"])
    assert layers["depth"].shape == (48, 96)


def test_level_layers_split_the_beauty_exactly(exr_render):
    """Focus and context split one extinction: their transmittances multiply to the beauty's (up to
    the sampling noise of a DRAFT render, 4 samples, at the silhouettes)."""
    layers, _, png, _ = exr_render
    a_b, a_f, a_c = (layers[n][..., 3] for n in ("beauty", "focus", "context"))
    err = np.abs((1 - a_b) - (1 - a_f) * (1 - a_c))
    assert err.mean() < 0.005 and np.percentile(err, 99) < 0.06
    # the beauty EXR is the PNG before 8-bit encoding
    assert np.abs(a_b - png[..., 3]).max() <= 2 / 255


def test_three_levels_get_a_layer_each_that_split_the_beauty(tmp_path):
    """A teeth level over the bone and skin: one EXR layer per level, their transmittances multiply to the
    beauty's, and the focus layer is the first level's."""
    import bpy  # noqa: F401

    from npr_anatomy_addon.outputs import exr_layers

    cfg = tmp_path / "three.toml"
    cfg.write_text(
        '[[look.levels]]\nname = "teeth"\nmin_density = 0.85\nshading = "TOON"\n'
        "[look.transfer_function.skin]\nopacity = 0.3\n"
    )
    r = _cli(
        "render",
        str(cfg),
        "--scan",
        HEAD_SMALL,
        "--size",
        "64x64",
        "--quality",
        "DRAFT",
        "--exr",
        "--output",
        str(tmp_path / "three.png"),
        "--cache-dir",
        str(tmp_path / "c"),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    layers, _ = exr_layers.read_multilayer_exr(str(tmp_path / "three.exr"))
    assert {"level_teeth", "level_bone", "level_skin", "focus", "context"} <= set(layers)
    assert np.array_equal(layers["focus"], layers["level_teeth"])
    a_b = layers["beauty"][..., 3]
    product = np.prod([1 - layers[f"level_{n}"][..., 3] for n in ("teeth", "bone", "skin")], axis=0)
    err = np.abs((1 - a_b) - product)
    assert err.mean() < 0.005 and np.percentile(err, 99) < 0.06
    assert all(layers[f"level_{n}"][..., 3].max() > 0.05 for n in ("teeth", "bone", "skin")), "each level shows"


def test_focus_layer_is_empty_where_only_skin_is(exr_render):
    """The phantom: bone sphere on one side, soft-tissue sphere on the other (anterior view)."""
    layers, _, _, _ = exr_render
    a_f, a_c = layers["focus"][..., 3], layers["context"][..., 3]
    halves = [slice(0, 48), slice(48, 96)]
    bone_half = max(halves, key=lambda s: a_f[:, s].sum())
    soft_half = halves[1] if bone_half == halves[0] else halves[0]
    assert a_f[:, bone_half].max() > 0.9
    assert a_c[:, soft_half].max() > 0.3
    assert a_f[:, soft_half].max() < 0.01  # no focus where only skin is
    # (over the bone the context layer is not empty: the bone's partial-volume boundary passes
    # through skin densities, a shell that belongs to the skin level by definition)


def test_transparent_outside_the_anatomy_and_depth_empty_there(exr_render):
    layers, _, png, _ = exr_render
    empty = png[..., 3] == 0
    assert empty.mean() > 0.3 and empty[0].all() and empty[-1].all()
    assert np.all(layers["depth"][empty & (layers["beauty"][..., 3] < 1e-4)] == 1e10)


def test_depth_layer_is_the_distance_to_the_surface(exr_render):
    """Sphere fronts: nearest at the centre of each disk, farther towards the rim, finite where seen."""
    layers, _, _, _ = exr_render
    depth, a_f = layers["depth"], layers["focus"][..., 3]
    seen = a_f > 0.9
    assert np.isfinite(depth[seen]).all() and (depth[seen] < 1.0).all() and (depth[seen] > 0.01).all()
    ys, xs = np.nonzero(seen)
    cy, cx = int(round(ys.mean())), int(round(xs.mean()))
    rim = [(y, x) for y, x in zip(ys, xs) if abs(x - cx) == (np.abs(xs - cx)).max()]
    assert depth[cy, cx] < min(depth[y, x] for y, x in rim)


def test_exr_header_records_the_config(exr_render):
    _, header, _, cfg = exr_render
    made = config.from_dict(tomllib.loads(header[CONFIG_KEY]), os.path.dirname(cfg))
    assert made.look.to_dict() == config.load(cfg).look.to_dict()
    assert made.output.exr is True


def test_exr_is_a_multilayer_image_for_blender(exr_render, tmp_path):
    import bpy

    layers, _, _, cfg = exr_render
    path = os.path.join(os.path.dirname(cfg), "fig.exr")
    img = bpy.data.images.load(path)
    try:
        img.update()
    except RuntimeError:  # multilayer images have no single buffer: Blender says so
        pass
    assert img.type == "MULTILAYER"
    bpy.data.images.remove(img)


def test_turntable_numbered_frames_and_preview(tmp_path):
    cfg = _phantom_config(tmp_path, size=[40, 24])
    r = _cli(
        "render",
        str(cfg),
        "--turntable",
        "4",
        "--output",
        str(tmp_path / "turn" / "spin.png"),
        "--cache-dir",
        str(tmp_path / "c"),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    names = sorted(os.listdir(tmp_path / "turn"))
    assert names == ["spin_0001.png", "spin_0002.png", "spin_0003.png", "spin_0004.png", "spin_turntable.gif"]
    frames = [Image.open(tmp_path / "turn" / n) for n in names[:4]]
    azimuths = [config.from_dict(tomllib.loads(f.text[CONFIG_KEY]), str(tmp_path)).camera.azimuth for f in frames]
    assert azimuths == [0.0, 90.0, 180.0, -90.0]
    px = [np.asarray(f).astype(int) for f in frames]
    assert np.abs(px[0] - px[1]).max() > 50  # the view turns
    # frame 1 is the still's view, from the turntable's one distance (the one that fits every azimuth, so the
    # subject turns in place): centred as the still is, no larger
    assert (
        _cli(
            "render",
            str(cfg),
            "--output",
            str(tmp_path / "still.png"),
            "--size",
            "40x24",
            "--cache-dir",
            str(tmp_path / "c"),
        ).returncode
        == 0
    )
    still = np.asarray(Image.open(tmp_path / "still.png"))[..., 3] > 12
    first = px[0][..., 3] > 12
    for a, b in ((still.any(axis=0), first.any(axis=0)), (still.any(axis=1), first.any(axis=1))):
        ia, ib = np.nonzero(a)[0], np.nonzero(b)[0]
        assert abs((ia[0] + ia[-1]) - (ib[0] + ib[-1])) / 2 <= 1.0 and ib[-1] - ib[0] <= ia[-1] - ia[0]
    gif = Image.open(tmp_path / "turn" / "spin_turntable.gif")
    assert gif.n_frames == 4 and gif.size == (40, 24)


def test_output_settings_are_validated(tmp_path):
    base = _phantom_config(tmp_path)
    text = base.read_text()
    for old, new, key in (
        ("turntable = 0", "turntable = -3", "turntable"),
        ("exr = false", 'exr = "yes"', "exr"),
        ("turntable = 0", "turntable = 2.5", "turntable"),
    ):
        bad = tmp_path / f"bad_{key}.toml"
        bad.write_text(text.replace(old, new))
        with pytest.raises(LookError, match=f"output.{key}"):
            config.load(bad)
    r = _cli("render", str(base), "--turntable", "-1")
    assert r.returncode == 1 and "--turntable -1" in r.stderr


def test_blender_script_entry_renders_and_reports(tmp_path):
    script = os.path.join(ROOT, "npr_anatomy_addon", "blender_cli.py")
    r = _cli("--help", script=script)
    assert r.returncode == 0 and "render" in r.stdout and "blender -b -P" in r.stdout
    ill = illustration.Illustration(HEAD_SMALL)
    ill.import_settings.orientation = "LPI"
    ill.look.render.quality = "DRAFT"
    ill.output.size = [32, 32]
    config.save(ill, tmp_path / "head.toml")
    r = _cli(
        "render",
        str(tmp_path / "head.toml"),
        "--output",
        str(tmp_path / "head.png"),
        "--cache-dir",
        str(tmp_path / "c"),
        script=script,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert Image.open(tmp_path / "head.png").size == (32, 32)
    r = _cli("render", str(tmp_path / "nope.toml"), script=script)
    assert r.returncode == 1 and "nope.toml: config file not found" in r.stderr
