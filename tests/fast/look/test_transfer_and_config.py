# SPDX-License-Identifier: GPL-3.0-or-later
"""The transfer-function point algorithm and the TOML config files, without Blender."""

from __future__ import annotations

import os
import tomllib

import numpy as np
import pytest
from support.paths import ROOT

from npr_anatomy_addon.io.samples import shipped_looks
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.look.transfer import Peak, TFPoint, TransferFunction, control_points, evaluate, peak_corners
from npr_anatomy_addon.ui.tf_plot import plot_pixels

LOOKS = shipped_looks()  # the look files, not the example batch plan


def test_overlapping_peaks_take_the_maximum():
    peaks = (Peak(0.3, 0.1, 0.2, (1, 0, 0)), Peak(0.6, 0.5, 0.9, (0, 1, 0)), Peak(0.98, 0.02, 1.0, (0, 0, 1)))
    pts = control_points(peaks)
    xs = np.linspace(0, 1, 501)
    got = [evaluate(pts, x)[1] for x in xs]
    want = [max(float(np.interp(x, *zip(*peak_corners(p)), left=0, right=0)) for p in peaks) for x in xs]
    assert np.allclose(got, want, atol=1e-9)
    assert len(pts) <= 32 and [p.density for p in pts] == sorted(p.density for p in pts)


def test_extra_points_are_added():
    tf = TransferFunction(extra_points=[TFPoint(0.55, (1, 1, 1), 0.7)])
    assert any(p.density == 0.55 and p.opacity == 0.7 for p in tf.points())


@pytest.mark.parametrize("path", LOOKS, ids=os.path.basename)
def test_shipped_looks_are_short_portable_and_round_trip_exactly(path, tmp_path):
    """A shipped look holds no scan settings, only what differs from the default look, and saving
    what it loads writes the same file again, byte for byte."""
    text = open(path, encoding="utf-8").read()
    data = tomllib.loads(text)
    assert "scan" not in data and len(text.splitlines()) <= 45
    ill = config.load(path, need_scan=False)
    out = tmp_path / "again.toml"
    config.save(ill, out)
    assert out.read_text(encoding="utf-8") == text
    # the full form (every setting written out) is the same look
    config.save(ill, tmp_path / "full.toml", full=True)
    full = config.load(tmp_path / "full.toml", need_scan=False)
    assert full.look.to_dict() == ill.look.to_dict()
    assert len((tmp_path / "full.toml").read_text().splitlines()) > 150


@pytest.mark.parametrize("path", LOOKS, ids=os.path.basename)
def test_every_shipped_look_copies_exactly(path):
    """A copy (the panel stores one, a material records one) is the same look, also when the look drops
    a default level (the CT angiography look has no "bone" level): the dict it is copied through says so."""
    import json

    look = config.load(path, need_scan=False).look
    assert look.copy().to_dict() == look.to_dict()
    assert Look.from_dict(json.loads(json.dumps(look.full_dict()))).to_dict() == look.to_dict()


def test_save_leaves_no_temporary_and_keeps_neighbours(tmp_path):
    keep = tmp_path / "look.toml.tmp"
    keep.write_text("a user's file")
    ill = config.load(LOOKS[0], need_scan=False)
    config.save(ill, tmp_path / "look.toml")
    assert keep.read_text() == "a user's file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["look.toml", "look.toml.tmp"]


def test_plot_shows_histogram_curve_and_thresholds():
    look = Look()
    img = plot_pixels(look, [0, 10, 100, 10, 0] * 20, size=(200, 100))
    assert img.shape == (100, 200, 4)
    x = int(look.levels[0].min_density * 200)
    assert np.all(img[::2, x, :3] == 1.0)  # the level threshold, dotted
    bone = int(look.transfer_function.bone.center * 200)
    assert img[50, bone, 0] > 0.4  # the bone peak filled in its colour


def test_pure_modules_import_without_blender():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['bpy'] = None; sys.path.insert(0, %r)\n"
        "import npr_anatomy_addon.look.config_files, npr_anatomy_addon.look.model, "
        "npr_anatomy_addon.look.transfer, npr_anatomy_addon.look.illustration, "
        "npr_anatomy_addon.io.import_settings, npr_anatomy_addon.io.scan_info, "
        "npr_anatomy_addon.ui.tf_plot, shader_nodes.styles, shader_nodes.effects, shader_nodes.schema" % ROOT
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_extension_wheels_match_the_development_requirements():
    """What the zip carries (tools/build_extension.py PACKAGES) is what the venv tests with."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("build_extension", os.path.join(ROOT, "tools", "build_extension.py"))
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    with open(os.path.join(ROOT, "requirements-dev.txt")) as fh:
        pins = dict(line.strip().lower().split("==") for line in fh if "==" in line)
    for package, version in build.PACKAGES.items():
        assert pins.get(package.lower()) == version, package


def test_a_minimum_depth_belongs_to_a_level_before_the_last():
    """The last level holds what no other takes, at any depth: a minimum depth there is refused in
    one line naming it; on the first level it is a derived "depth" slot (computed once per scan)."""
    from npr_anatomy_addon.look.model import LookError
    from npr_anatomy_addon.volume import label_grids

    look = Look()
    look.levels[-1].min_depth = 5.0
    with pytest.raises(LookError, match=r"levels\[skin\]\.min_depth"):
        look.validate()
    look = Look()
    assert "depth" not in label_grids.slots(look.validate(), {})
    look.levels[0].min_depth = 12.0
    assert label_grids.slots(look.validate(), {})["depth"].kind == "depth"
