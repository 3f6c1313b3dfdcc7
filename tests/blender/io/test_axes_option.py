# SPDX-License-Identifier: GPL-3.0-or-later
"""The shared UNC CThead as first published (identity direction although its slices run from the top of the
head down) renders upside down; ``render --axes LPI`` makes its front view the bundled copy's (whose header
states its axes): upright and facing you."""

from __future__ import annotations

import subprocess
import sys

import bpy
import numpy as np
from PIL import Image
from support.paths import HEAD, ROOT, shared

from npr_anatomy_addon import api
from npr_anatomy_addon.look.illustration import Camera, Illustration, Output

TOON = "sample_configs/toon_bone.toml"


def _grey(png):
    """Premultiplied grey levels (0..1) of a rendered PNG."""
    with Image.open(png) as im:
        a = np.asarray(im.convert("RGBA")).astype(float) / 255
    return a[..., :3].mean(axis=2) * a[..., 3]


def _render(scan, out, tmp):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    ill = api.load_look(TOON)
    ill.look.render.quality = "PREVIEW"
    obj = api.import_scan(scan, cache_dir=str(tmp / "cache"))
    made = Illustration(scan, ill.import_settings, ill.look, Camera(view="ANTERIOR"), Output(size=[48, 48]))
    return api.render(obj, out, made)[0]


def test_the_published_cthead_is_upside_down_and_axes_lpi_sets_it_upright(tmp_path):
    published = shared("ct_head", "CThead.mha")
    bundled = _grey(_render(HEAD, tmp_path / "bundled.png", tmp_path))
    as_published = _grey(_render(published, tmp_path / "published.png", tmp_path))
    fixed = tmp_path / "fixed.png"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "npr_anatomy_addon",
            "render",
            TOON,
            "--scan",
            published,
            "--axes",
            "LPI",
            "--size",
            "48",
            "--quality",
            "PREVIEW",
            "--output",
            str(fixed),
            "--cache-dir",
            str(tmp_path / "cache"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    # the same voxels: with its axes set, the published file renders as the bundled copy does
    assert np.abs(_grey(fixed) - bundled).mean() < 0.01
    assert np.abs(as_published - bundled).mean() > 0.04  # as published: another picture (upside down)
