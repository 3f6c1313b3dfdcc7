# SPDX-License-Identifier: GPL-3.0-or-later
"""Config files: the shipped samples load and round-trip; bad files say which key is wrong."""

from __future__ import annotations

import os
import re

import pytest
from support.paths import ROOT

from npr_anatomy_addon.io.samples import shipped_looks
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look.model import LookError

SAMPLES = shipped_looks()  # the look files, not the example batch plan
BASE = os.path.join(ROOT, "sample_configs", "focus_context_skull.toml")


def _base(tmp_path):
    """The default illustration of the bundled CT head, written out in full (every setting)."""
    from npr_anatomy_addon.look.illustration import Illustration

    path = tmp_path / "base.toml"
    config.save(
        Illustration(os.path.join(ROOT, "npr_anatomy_addon", "data", "samples", "ct_head", "CThead.mha")),
        path,
        full=True,
    )
    return path


def test_samples_exist_load_and_round_trip(tmp_path):
    assert len(SAMPLES) >= 8
    for path in SAMPLES:
        ill = config.load(path, need_scan=False)
        assert ill.scan == ""  # a look file: the scan is named when rendering (--scan)
        copy = tmp_path / os.path.basename(path)
        config.save(ill, copy)
        again = config.load(copy, need_scan=False)
        assert again.look.to_dict() == ill.look.to_dict()
        assert again.import_settings.to_dict() == ill.import_settings.to_dict()


def _bad(tmp_path, old, new):
    text = _base(tmp_path).read_text(encoding="utf-8")
    assert old in text, old
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(LookError) as info:
        config.load(path)
    msg = str(info.value)
    assert str(path) in msg
    return msg


def test_bad_values_name_the_key(tmp_path):
    assert "look.levels[0].shading: 'TOOM'" in _bad(tmp_path, 'shading = "PHONG"', 'shading = "TOOM"')
    msg = _bad(tmp_path, "color = [0.06, 0.04, 0.03]", "color = [0.06, 0.04]")
    assert "contours.color: expected a colour of 3 components" in msg
    assert "contours.threshold: 1.5 is out of range" in _bad(tmp_path, "threshold = 0.3", "threshold = 1.5")
    assert "unknown key(s) 'colour'" in _bad(tmp_path, "strength = 0.9", "colour = 0.9")
    assert "scan: unknown key(s) 'file'" in _bad(tmp_path, 'path = "', 'file = "')
    text = _base(tmp_path).read_text(encoding="utf-8")
    scan_line = re.search(r'^path = ".*"\n', text, re.M).group(0)
    assert "scan.path: missing" in _bad(tmp_path, scan_line, "")
    assert "not valid TOML" in _bad(tmp_path, "[look]", "[look")
    assert "scan.import.orientation" in _bad(tmp_path, 'orientation = ""', 'orientation = "LPX"')


def test_relative_scan_path_resolves_against_config_folder(tmp_path):
    sub = tmp_path / "figs"
    sub.mkdir()
    (sub / "fig.toml").write_text('[scan]\npath = "scans/head.mha"\n')
    assert config.load(sub / "fig.toml").scan == str(sub / "scans" / "head.mha")
    with pytest.raises(LookError, match="config file not found"):
        config.load(tmp_path / "none.toml")


def _cli(*args, cwd=ROOT):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "npr_anatomy_addon", *args], cwd=cwd, capture_output=True, text=True, timeout=600
    )


def test_render_batch_two_configs_two_scans(tmp_path):
    """Two configs x two scans: four images; the second scan has the first's file name in another
    folder (two patients' scans), so each output name carries a short hash of its scan's path."""
    import numpy as np
    from PIL import Image
    from support.paths import HEAD_SMALL

    head_copy = tmp_path / "other" / "headsq.mha"
    head_copy.parent.mkdir()
    import SimpleITK as sitk

    sitk.WriteImage(sitk.ReadImage(HEAD_SMALL)[:, :, 10:80], str(head_copy))
    configs = [os.path.join(ROOT, "sample_configs", n) for n in ("toon_bone.toml", "two_tone_head.toml")]
    r = _cli(
        "render",
        *configs,
        "--scan",
        HEAD_SMALL,
        "--scan",
        str(head_copy),
        "--output",
        str(tmp_path / "out"),
        "--size",
        "48x40",
        "--cache-dir",
        str(tmp_path / "cache"),
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "[4/4]" in r.stdout and "rendered 4 of 4 images" in r.stdout
    names = sorted(os.listdir(tmp_path / "out"))
    assert len(names) == 4 and all(re.fullmatch(r"(toon_bone|two_tone_head)-headsq_[0-9a-f]{6}\.png", n) for n in names)
    assert len({n.split("-")[1] for n in names}) == 2  # one suffix per scan, the same for both looks
    ims = {n: np.asarray(Image.open(tmp_path / "out" / n)) for n in names}
    toon = [im for n, im in ims.items() if n.startswith("toon_bone")]
    assert not np.array_equal(toon[0], toon[1])  # two scans, two pictures: neither overwrote the other
    for im in ims.values():
        assert im.shape == (40, 48, 4) and im[..., 3].max() == 255 and im[0, 0, 3] == 0


def test_render_bad_input_exits_non_zero_with_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[look.levels]]\nname = "bone"\nshading = "TOOM"\n')
    r = _cli(
        "render",
        str(bad),
        "--scan",
        os.path.join(ROOT, "npr_anatomy_addon", "data", "samples", "ct_head", "CThead.mha"),
        "--output",
        str(tmp_path / "x.png"),
    )
    assert r.returncode == 1 and "bad.toml" in r.stderr and "'TOOM'" in r.stderr
    assert not (tmp_path / "x.png").exists()
    r = _cli(
        "render",
        BASE,
        "--scan",
        str(tmp_path / "missing.mha"),
        "--output",
        str(tmp_path / "o"),
        "--size",
        "32x32",
        "--keep-going",
    )
    assert r.returncode == 1 and "missing.mha: file not found" in r.stderr and "0 of 1" in r.stdout
    r = _cli("render", BASE, "--size", "big")
    assert r.returncode == 1 and "--size 'big'" in r.stderr
    r = _cli("render", BASE, "--output", str(tmp_path / "y.png"))
    assert r.returncode == 1 and "focus_context_skull.toml: scan.path: missing" in r.stderr and "--scan" in r.stderr


def test_rendered_png_records_its_config_dpi_and_background(tmp_path):
    import tomllib

    import numpy as np
    from PIL import Image

    head = os.path.join(ROOT, "npr_anatomy_addon", "data", "samples", "ct_head_small", "headsq.mhd")
    text = f'[scan]\npath = "{head}"\n[output]\nbackground = [0.2, 0.4, 0.6]\ndpi = 600.0\nsize = [40, 32]\n'
    cfg = tmp_path / "fig.toml"
    cfg.write_text(text)
    out = tmp_path / "fig.png"
    r = _cli("render", str(cfg), "--output", str(out), "--cache-dir", str(tmp_path / "c"))
    assert r.returncode == 0, r.stderr[-2000:]
    im = Image.open(out)
    assert im.size == (40, 32) and round(im.info["dpi"][0]) == 600
    px = np.asarray(im.convert("RGBA"))
    assert np.abs(px[0, 0].astype(int) - (124, 170, 203, 255)).max() <= 1, "sRGB of (0.2, 0.4, 0.6), opaque"
    from npr_anatomy_addon.core.png_metadata import CONFIG_KEY, read_text

    assert im.text[CONFIG_KEY] == read_text(out)[CONFIG_KEY]  # a standard chunk other tools read
    made = config.from_dict(tomllib.loads(read_text(out)[CONFIG_KEY]), str(tmp_path))
    again = config.load(cfg)
    # by default the image names the scan's file, not its folders (a shared image leaks no paths)
    assert made.look.to_dict() == again.look.to_dict() and made.scan == str(tmp_path / "headsq.mhd")
    assert ROOT not in read_text(out)[CONFIG_KEY]
    # the same config renders the same image again (fixed seeds); record_scan_path keeps the full path
    cfg.write_text(text + "record_scan_path = true\n")
    out2 = tmp_path / "fig2.png"
    assert _cli("render", str(cfg), "--output", str(out2), "--cache-dir", str(tmp_path / "c")).returncode == 0
    assert np.array_equal(np.asarray(Image.open(out2)), np.asarray(Image.open(out)))
    assert config.from_dict(tomllib.loads(read_text(out2)[CONFIG_KEY]), str(tmp_path)).scan == head


def test_camera_orbit_matches_the_view_presets(fresh):
    """Azimuth 90 from the front is the view from the patient's left; elevation 89 looks from above."""
    import bpy
    from mathutils import Vector
    from support.paths import HEAD_SMALL

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.scene import camera as camera_mod
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume.pipeline import prepare_volume

    obj = scan_object.create_scan_object(prepare_volume(HEAD_SMALL, ImportSettings(orientation="LPI")))
    sc = bpy.context.scene
    lo, hi = camera_mod.world_bounds(obj, "tissue_bounds")
    centre = (lo + hi) / 2
    cam = camera_mod.frame_camera(sc, obj, "ANTERIOR", azimuth=90.0)
    d = (cam.location - centre).normalized()
    assert (d - Vector((1, 0, 0))).length < 1e-6
    cam = camera_mod.frame_camera(sc, obj, "ANTERIOR", elevation=89.0)
    assert (cam.location - centre).normalized().z > 0.99
    far = (camera_mod.frame_camera(sc, obj, "LEFT").location - centre).length
    near = (camera_mod.frame_camera(sc, obj, "LEFT", zoom=2.0).location - centre).length
    assert abs(near - far / 2) < 1e-6


def test_a_look_is_validated_once_per_render(tmp_path, monkeypatch, fresh):
    """Validated where it enters (the config file), not again by every step of the render."""
    from support.paths import HEAD_SMALL

    from npr_anatomy_addon.__main__ import main
    from npr_anatomy_addon.look.model import Look

    calls = []
    rules = Look.rules
    monkeypatch.setattr(Look, "rules", lambda self: (calls.append(1), rules(self))[1])
    assert (
        main(
            [
                "render",
                BASE,
                "--scan",
                HEAD_SMALL,
                "--size",
                "24x24",
                "--output",
                str(tmp_path / "o.png"),
                "--cache-dir",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    assert len(calls) == 1


def test_a_short_look_and_its_full_form_render_the_same_pixels(tmp_path):
    """The shipped look file (a few lines) and the same look written out in full (every setting)."""
    import numpy as np
    from PIL import Image
    from support.paths import HEAD_SMALL

    from npr_anatomy_addon.__main__ import main

    short = os.path.join(ROOT, "sample_configs", "hatched_skull.toml")
    full = tmp_path / "hatched_full.toml"
    config.save(config.load(short, need_scan=False), full, full=True)
    assert len(full.read_text().splitlines()) > 10 * len(open(short).read().splitlines())
    for cfg, out in ((short, "short.png"), (str(full), "full.png")):
        assert (
            main(
                [
                    "render",
                    cfg,
                    "--scan",
                    HEAD_SMALL,
                    "--size",
                    "64x64",
                    "--quality",
                    "DRAFT",
                    "--output",
                    str(tmp_path / out),
                    "--cache-dir",
                    str(tmp_path / "c"),
                ]
            )
            == 0
        )
    a, b = (np.asarray(Image.open(tmp_path / n)) for n in ("short.png", "full.png"))
    assert np.array_equal(a, b) and a[..., 3].max() == 255
