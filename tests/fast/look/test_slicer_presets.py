# SPDX-License-Identifier: GPL-3.0-or-later
"""3D Slicer presets as looks: the transfer function renders the preset's functions (compared at the
preset's own points, where VTK's and ours agree exactly, and between them within the difference of
interpolating opacity vs extinction); untrusted files refused in words; long presets simplified."""

from __future__ import annotations

import math
import os
import re

import pytest
from support.paths import TEST_DATA

from npr_anatomy_addon.core.errors import LookError
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look import slicer_presets

SAMPLE = os.path.join(TEST_DATA, "slicer_presets_sample.xml")
SLICER = os.path.join(TEST_DATA, "slicer", "presets.xml")  # 3D Slicer's own
MRI_META = {
    "modality": "OTHER",
    "settings": {"modality": "AUTO"},
    "mapping": {"mode": "PERCENTILE", "low": 2.0, "high": 300.0, "unit": ""},
}


def _density(hu, s=ImportSettings()):
    return (hu - s.hu_low) / (s.hu_high - s.hu_low)


def test_a_preset_becomes_a_look_with_the_same_functions():
    presets = slicer_presets.read_presets(SAMPLE)
    assert [p.name for p in presets] == ["Test Bone Ivory", "Test Soft, flat"]
    for p in presets:
        look = slicer_presets.to_look(p)
        tf = look.transfer_function
        assert [lv.name for lv in look.levels] == ["tissue"] and look.modality == "CT"
        assert look.levels[0].shading == ("PHONG" if p.shade else "NONE")
        for hu in sorted({x for x, _ in p.opacity + p.colour if -1024 <= x <= 1700}):
            colour, alpha = tf.evaluate(_density(hu))
            want = -math.log(1 - min(slicer_presets._at(p.opacity, hu), 0.999999))
            assert alpha * tf.opacity_scale == pytest.approx(want, abs=1e-6), (p.name, hu)
            want = tuple(slicer_presets.linear(c) for c in slicer_presets._at(p.colour, hu))  # display -> linear
            assert colour == pytest.approx(want, abs=1e-6), (p.name, hu)
        for hu in range(-1000, 1700, 37):  # between points: opacity vs extinction interpolated
            _, alpha = tf.evaluate(_density(hu))
            a = 1 - math.exp(-alpha * tf.opacity_scale)
            assert a == pytest.approx(slicer_presets._at(p.opacity, hu), abs=0.03), (p.name, hu)
    ivory = slicer_presets.to_look(presets[0])
    assert ivory.levels[0].phong.shininess == 16 and ivory.levels[0].phong.ambient == pytest.approx(0.2)


def test_the_converter_writes_look_files_that_load(tmp_path):
    paths = slicer_presets.convert(SAMPLE, str(tmp_path / "looks"))
    assert [os.path.basename(p) for p in paths] == ["test_bone_ivory.toml", "test_soft_flat.toml"]
    back = config.load(paths[0], need_scan=False).look
    made = slicer_presets.to_look(slicer_presets.read_presets(SAMPLE)[0])
    assert back.levels[0].to_dict() == made.levels[0].to_dict()
    for a, b in zip(back.transfer_function.points(), made.transfer_function.points(), strict=True):
        assert (a.density, a.opacity, *a.color) == pytest.approx((b.density, b.opacity, *b.color), abs=1e-5)


def test_a_long_preset_keeps_its_shape_in_16_points():
    xs = [-1024 + 40 * k for k in range(40)]
    p = slicer_presets.Preset(
        "long",
        [(x, 0.5 + 0.5 * math.sin(x / 150)) for x in xs],
        [(x, (0.5, 0.5 + 0.4 * math.sin(x / 300), 0.5)) for x in xs],
    )
    pts = slicer_presets.merged(p, -1024, 1700)
    assert len(pts) == 16 and pts[0][0] == -1024 and pts[-1][0] == 1700
    tf = slicer_presets.to_look(p).transfer_function
    worst = max(
        abs(1 - math.exp(-tf.evaluate(_density(x))[1] * tf.opacity_scale) - slicer_presets._at(p.opacity, x))
        for x in range(-1024, 560, 10)
    )
    assert worst < 0.2, worst


@pytest.mark.parametrize(
    "text, words",
    [
        ('<!DOCTYPE x [<!ENTITY a "b">]><MRMLScene/>', "declares a DTD"),
        ("<MRMLScene><VolumeProperty", "is not XML"),
        ("<MRMLScene/>", "holds no VolumeProperty"),
        (
            '<MRMLScene><VolumeProperty name="x" scalarOpacity="4 0 0 1" colorTransfer="4 0 0 0 0"/></MRMLScene>',
            "says 4 numbers in groups of 2, holds 3",
        ),
        (
            '<MRMLScene><VolumeProperty name="x" scalarOpacity="4 10 0 5 1" colorTransfer="4 0 0 0 0"/></MRMLScene>',
            "must not decrease",
        ),
        (
            '<MRMLScene><VolumeProperty name="x" scalarOpacity="2 0 a" colorTransfer="4 0 0 0 0"/></MRMLScene>',
            "not a list of numbers",
        ),
    ],
)
def test_bad_presets_files_are_refused_in_words(tmp_path, text, words):
    path = tmp_path / "presets.xml"
    path.write_text(text)
    with pytest.raises(LookError, match=words) as err:
        slicer_presets.read_presets(str(path))
    assert str(path) in str(err.value)


def test_all_31_of_slicers_presets_convert_each_for_its_modality(tmp_path):
    paths = slicer_presets.convert(SLICER, str(tmp_path / "looks"))
    presets = slicer_presets.read_presets(SLICER)
    assert len(paths) == len(presets) == 31
    kinds = {}
    for p, path in zip(presets, paths):
        text = open(path, encoding="utf-8").read()
        assert "-0.0" not in text and not re.search(r"= \[\n {4}[^{]", text), f"{path}: inline arrays, no -0.0"
        look = config.load(path, need_scan=False).look
        kinds[p.name] = look.modality
        unit = "HU" if look.modality == "CT" else "units"
        assert all(pt.at.endswith(" " + unit) for pt in look.transfer_function.extra_points), p.name
        assert len(look.transfer_function.extra_points) <= 16
    assert {k for n, k in kinds.items() if n.startswith("CT-")} == {"CT"}
    assert kinds["MR-Default"] == kinds["MR-Angio"] == kinds["MR-MIP"] == "MRI" and kinds["MR-T2-Brain"] == "MRI_T2"
    assert kinds["US-Fetal"] == kinds["uCT-Skull"] == kinds["DTI-FA-Brain"] == "OTHER"
    notes = {p.name: slicer_presets.notes(p) for p in presets}
    assert notes["CT-Bone"] == "" and "raw MRI intensities" in notes["MR-Default"]
    assert "MIP" in notes["CT-MIP"] and "gradient opacity" in notes["US-Fetal"]


def test_an_mri_preset_is_placed_in_the_scans_own_units_and_cut_at_its_window():
    from npr_anatomy_addon.look.placement import modality_note, placed

    mr = slicer_presets.to_look(next(p for p in slicer_presets.read_presets(SLICER) if p.name == "MR-Default"))
    tf = placed(mr, MRI_META, "t1.nii").transfer_function
    pts = tf.extra_points
    assert all(not p.at for p in pts) and len(pts) <= len(mr.transfer_function.extra_points)
    assert pts[0].density == 0.0 and pts[-1].density == 1.0, "cut at the window's ends"
    preset = next(p for p in slicer_presets.read_presets(SLICER) if p.name == "MR-Default")
    for units in (2.0, 20.0, 40.0, 120.0, 220.0, 300.0):  # the preset's functions at the scan's values
        colour, alpha = tf.evaluate((units - 2.0) / 298.0)
        want = -math.log(1 - slicer_presets._at(preset.opacity, units))
        assert alpha * tf.opacity_scale == pytest.approx(want, abs=0.02), units
        assert colour[0] == pytest.approx(
            slicer_presets.linear(slicer_presets._at(preset.colour, units)[0]), abs=0.02
        ), units
    assert "kind is not known" in modality_note(mr, MRI_META, "t1.nii")


def test_an_mri_look_applies_to_a_scan_of_unknown_kind_and_is_refused_on_a_known_other_kind():
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.look.placement import modality_note, placed

    mr = Look.from_dict({"modality": "MRI"})
    assert placed(mr, MRI_META) is mr and modality_note(mr, MRI_META).startswith("the scan: the look is made for MRI")
    assert modality_note(mr, {**MRI_META, "modality": "MRI_T1"}) == ""
    for meta, kind in (
        ({**MRI_META, "settings": {"modality": "OTHER"}}, "OTHER"),
        ({**MRI_META, "modality": "CT"}, "CT"),
    ):
        with pytest.raises(LookError, match=f"t1.nii: the look is made for MRI scans, this one is {kind}"):
            placed(mr, meta, "t1.nii")


def test_placed_points_never_add_points_and_keep_the_function():
    from npr_anatomy_addon.look.transfer import TFPoint, evaluate, placed_points

    raw = [
        TFPoint(0.0, (0, 0, 0), 0.0, at="-1"),
        TFPoint(0.0, (1, 0, 0), 0.5, at="0.5"),
        TFPoint(0.0, (1, 1, 1), 1.0, at="2"),
    ]
    out = placed_points(raw, float)
    assert [p.density for p in out] == [0.0, 0.5, 1.0] and len(out) <= len(raw)
    assert evaluate(out, 0.0)[1] == pytest.approx(1 / 3) and evaluate(out, 1.0)[1] == pytest.approx(2 / 3)
    assert [p.density for p in placed_points([TFPoint(0.0, (1, 1, 1), 0.4, at="3")], float)] == [0.0]


def test_a_placed_preset_point_dragged_in_the_ramp_lands_where_it_was_dropped():
    from npr_anatomy_addon.look import transfer_edit as tf_edit

    look = slicer_presets.to_look(next(p for p in slicer_presets.read_presets(SLICER) if p.name == "MR-Default"))
    _, pts = tf_edit.drawn(look, MRI_META)
    els = [(p.density, (*p.color, p.opacity)) for p in pts]
    k = 3
    els[k] = (els[k][0] + 0.05, els[k][1])
    look.transfer_function = tf_edit.ramp_edit(look, MRI_META, els)
    assert all(not p.at for p in look.transfer_function.extra_points), "plain densities after an edit"
    _, after = tf_edit.drawn(look, MRI_META)
    assert [v for p in after for v in (p.density, p.opacity)] == pytest.approx(
        [v for d, rgba in els for v in (d, rgba[3])], abs=1e-6
    )
