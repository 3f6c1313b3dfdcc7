# SPDX-License-Identifier: GPL-3.0-or-later
"""3D Slicer presets as looks: the transfer function renders the preset's functions (compared at the
preset's own points, where VTK's and ours agree exactly, and between them within the difference of
interpolating opacity vs extinction); untrusted files refused in words; long presets simplified."""

from __future__ import annotations

import math
import os

import pytest
from support.paths import TEST_DATA

from npr_anatomy_addon.core.errors import LookError
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look import slicer_presets

SAMPLE = os.path.join(TEST_DATA, "slicer_presets_sample.xml")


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
            assert colour == pytest.approx(slicer_presets._at(p.colour, hu), abs=1e-6), (p.name, hu)
        for hu in range(-1000, 1700, 37):   # between points: opacity vs extinction interpolated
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
    p = slicer_presets.Preset("long", [(x, 0.5 + 0.5 * math.sin(x / 150)) for x in xs],
                              [(x, (0.5, 0.5 + 0.4 * math.sin(x / 300), 0.5)) for x in xs])
    pts = slicer_presets.merged(p, -1024, 1700)
    assert len(pts) == 16 and pts[0][0] == -1024 and pts[-1][0] == 1700
    tf = slicer_presets.to_look(p).transfer_function
    worst = max(abs(1 - math.exp(-tf.evaluate(_density(x))[1] * tf.opacity_scale) - slicer_presets._at(p.opacity, x))
                for x in range(-1024, 560, 10))
    assert worst < 0.2, worst


@pytest.mark.parametrize("text, words", [
    ('<!DOCTYPE x [<!ENTITY a "b">]><MRMLScene/>', "declares a DTD"),
    ("<MRMLScene><VolumeProperty", "is not XML"),
    ("<MRMLScene/>", "holds no VolumeProperty"),
    ('<MRMLScene><VolumeProperty name="x" scalarOpacity="4 0 0 1" colorTransfer="4 0 0 0 0"/></MRMLScene>',
     "says 4 numbers in groups of 2, holds 3"),
    ('<MRMLScene><VolumeProperty name="x" scalarOpacity="4 10 0 5 1" colorTransfer="4 0 0 0 0"/></MRMLScene>',
     "must not decrease"),
    ('<MRMLScene><VolumeProperty name="x" scalarOpacity="2 0 a" colorTransfer="4 0 0 0 0"/></MRMLScene>',
     "not a list of numbers"),
])
def test_bad_presets_files_are_refused_in_words(tmp_path, text, words):
    path = tmp_path / "presets.xml"
    path.write_text(text)
    with pytest.raises(LookError, match=words) as err:
        slicer_presets.read_presets(str(path))
    assert str(path) in str(err.value)
