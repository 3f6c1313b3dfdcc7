# SPDX-License-Identifier: GPL-3.0-or-later
"""A converted 3D Slicer preset renders a CT in HU: the bone shows in the preset's ivory colour; Slicer's own
MR-Default renders a T1 MRI (a NIfTI without a modality tag) in Slicer's colours."""

from __future__ import annotations

import os

import numpy as np
import SimpleITK as sitk
from PIL import Image
from support.paths import TEST_DATA, shared

from npr_anatomy_addon.__main__ import main
from npr_anatomy_addon.look import slicer_presets

SAMPLE = os.path.join(TEST_DATA, "slicer_presets_sample.xml")
SLICER = os.path.join(TEST_DATA, "slicer", "presets.xml")  # 3D Slicer's own file


def test_the_command_line_converts_presets_and_a_look_renders(tmp_path, capsys):
    ct = shared("ct_abdomen", "example_ct.nii.gz")
    assert main(["slicer-presets", SAMPLE, "--output", str(tmp_path / "looks")]) == 0
    looks = capsys.readouterr().out.split()
    assert [os.path.basename(p) for p in looks] == ["test_bone_ivory.toml", "test_soft_flat.toml"]
    out = tmp_path / "ivory.png"
    assert (
        main(
            [
                "render",
                looks[0],
                "--scan",
                ct,
                "--size",
                "64x64",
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
    px = np.asarray(Image.open(out).convert("RGB")).astype(int)
    bone = (px.sum(axis=2) < 700) & (px[..., 0] > px[..., 2] + 20)  # warm, not the white background
    assert bone.sum() > 40, "the skeleton in the preset's ivory"
    assert main(["slicer-presets", str(tmp_path / "none.xml")]) == 1
    assert "none.xml: cannot be read" in capsys.readouterr().err


def _slicer_colour(scan: str, preset) -> np.ndarray:
    """The mean chromaticity (r, g, b over their sum) of the preset composited as VTK does it, on the scan seen
    from the front: its colour and opacity (per mm) functions at each voxel's value, front to back, unshaded
    (shading changes brightness, not chromaticity) in display colours. Pixels at least 90% opaque."""
    img = sitk.DICOMOrient(sitk.ReadImage(scan), "LPS")  # array [S..., P..., L...]: rays along +P
    arr = sitk.GetArrayFromImage(img).astype(np.float32)
    step = img.GetSpacing()[1]
    ox, oy = zip(*preset.opacity)
    cx, cc = [x for x, _ in preset.colour], np.array([c for _, c in preset.colour])
    clear, colour = np.ones((arr.shape[0], arr.shape[2])), np.zeros((arr.shape[0], arr.shape[2], 3))
    for y in range(arr.shape[1]):
        v = arr[:, y, :]
        a = 1 - (1 - np.clip(np.interp(v, ox, oy), 0, 0.999999)) ** step
        colour += (clear * a)[..., None] * np.stack([np.interp(v, cx, cc[:, k]) for k in range(3)], -1)
        clear *= 1 - a
    seen = clear < 0.1
    rgb = colour[seen] / (1 - clear[seen])[:, None]
    return (rgb / rgb.sum(axis=1, keepdims=True)).mean(axis=0)


def test_slicers_mr_default_renders_a_t1_mri_in_slicers_colours(tmp_path, capsys):
    mri = shared("mri_head", "MR.nii.gz")
    assert main(["slicer-presets", SLICER, "--output", str(tmp_path / "looks")]) == 0
    err = capsys.readouterr().err
    assert "note: MR-Default: its points are raw MRI intensities" in err and "note: CT-Bone" not in err
    out = tmp_path / "mr.png"
    assert (
        main(
            [
                "render",
                str(tmp_path / "looks" / "mr_default.toml"),
                "--scan",
                mri,
                "--size",
                "96",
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
    assert "the look is made for MRI scans and this scan's kind is not known" in capsys.readouterr().err
    px = np.asarray(Image.open(out).convert("RGBA")).astype(float)
    head = px[..., 3] > 250
    assert head.sum() > 0.3 * head.size, "the head fills the frame"
    rgb = px[..., :3][head]
    drawn = (rgb / rgb.sum(axis=1, keepdims=True)).mean(axis=0)
    preset = next(p for p in slicer_presets.read_presets(SLICER) if p.name == "MR-Default")
    want = _slicer_colour(mri, preset)
    assert want[0] > want[2] + 0.15, "Slicer's MR-Default: tan skin"
    assert np.abs(drawn - want).max() < 0.04, (drawn, want)  # 0.024 measured; display colours unconverted: 0.049


def test_slicers_ct_muscle_renders_the_abdomen_ct_in_slicers_colours(tmp_path, capsys):
    ct = shared("ct_abdomen", "example_ct.nii.gz")
    assert main(["slicer-presets", SLICER, "--output", str(tmp_path / "looks")]) == 0
    out = tmp_path / "muscle.png"
    assert (
        main(
            [
                "render",
                str(tmp_path / "looks" / "ct_muscle.toml"),
                "--scan",
                ct,
                "--size",
                "96",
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
    px = np.asarray(Image.open(out).convert("RGBA")).astype(float)
    rgb = px[..., :3][px[..., 3] > 250]
    drawn = (rgb / np.maximum(rgb.sum(axis=1, keepdims=True), 1)).mean(axis=0)
    want = _slicer_colour(ct, next(p for p in slicer_presets.read_presets(SLICER) if p.name == "CT-Muscle"))
    assert np.abs(drawn - want).max() < 0.04, (drawn, want)  # 0.017 measured
