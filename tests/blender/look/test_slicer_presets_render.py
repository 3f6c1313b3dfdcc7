# SPDX-License-Identifier: GPL-3.0-or-later
"""A converted 3D Slicer preset renders a CT in HU: the bone shows in the preset's ivory colour."""

from __future__ import annotations

import os

import numpy as np
from PIL import Image
from support.paths import TEST_DATA, shared

from npr_anatomy_addon.__main__ import main

SAMPLE = os.path.join(TEST_DATA, "slicer_presets_sample.xml")


def test_the_command_line_converts_presets_and_a_look_renders(tmp_path, capsys):
    ct = shared("ct_abdomen", "example_ct.nii.gz")
    assert main(["slicer-presets", SAMPLE, "--output", str(tmp_path / "looks")]) == 0
    looks = capsys.readouterr().out.split()
    assert [os.path.basename(p) for p in looks] == ["test_bone_ivory.toml", "test_soft_flat.toml"]
    out = tmp_path / "ivory.png"
    assert main(["render", looks[0], "--scan", ct, "--size", "64x64", "--quality", "DRAFT", "--output", str(out),
                 "--cache-dir", str(tmp_path / "c")]) == 0, capsys.readouterr().err
    px = np.asarray(Image.open(out).convert("RGB")).astype(int)
    bone = (px.sum(axis=2) < 700) & (px[..., 0] > px[..., 2] + 20)   # warm, not the white background
    assert bone.sum() > 40, "the skeleton in the preset's ivory"
    assert main(["slicer-presets", str(tmp_path / "none.xml")]) == 1
    assert "none.xml: cannot be read" in capsys.readouterr().err
