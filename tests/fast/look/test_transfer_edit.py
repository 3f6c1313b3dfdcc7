# SPDX-License-Identifier: GPL-3.0-or-later
"""Ramp edits mapped back onto the look (``tf_edit``), and shift/stretch (``transfer``), without Blender."""

from __future__ import annotations

import pytest

from npr_anatomy_addon.look import transfer_edit as tf_edit
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.look.placement import placed

META = {
    "modality": "CT",
    "calibrated_hu": True,
    "classes": {},
    "mapping": {"mode": "HU", "low": -1024.0, "high": 1700.0, "unit": "HU"},
}


def _elements(look):
    _, pts = tf_edit.drawn(look, META)
    return [(p.density, (*p.color, p.opacity)) for p in pts]


def _index(elements, x):
    return min(range(len(elements)), key=lambda i: abs(elements[i][0] - x))


def test_unchanged_elements_are_no_edit():
    assert tf_edit.ramp_edit(Look(), META, _elements(Look())) is None


@pytest.mark.parametrize("shift, stretch", [(0.0, 1.0), (0.04, 1.0), (0.0, 1.5), (-0.03, 0.8)])
def test_a_dragged_plateau_edge_lands_where_it_was_dropped_through_shift_and_stretch(shift, stretch):
    look = Look()
    look.transfer_function.shift, look.transfer_function.stretch = shift, stretch
    shown, _ = tf_edit.drawn(look, META)
    els = _elements(look)
    lo = shown.skin.center - shown.skin.width / 2
    k = _index(els, lo)
    els[k] = (els[k][0] - 0.02, els[k][1])
    look.transfer_function = tf_edit.ramp_edit(look, META, els)
    shown2, _ = tf_edit.drawn(look, META)
    hi = shown.skin.center + shown.skin.width / 2
    assert shown2.skin.center - shown2.skin.width / 2 == pytest.approx(lo - 0.02, abs=1e-5)
    assert shown2.skin.center + shown2.skin.width / 2 == pytest.approx(hi, abs=1e-5), "the other edge stays"


def test_a_foot_moves_the_whole_peak_and_a_placed_peak_becomes_plain():
    look = Look()
    look.transfer_function.bone.at = "300 HU"
    shown, _ = tf_edit.drawn(look, META)
    els = _elements(look)
    foot = shown.bone.center - shown.bone.width / 2 - 0.04
    k = _index(els, foot)
    assert els[k][0] == pytest.approx(foot, abs=1e-5)
    els[k] = (els[k][0] + 0.01, els[k][1])
    new = tf_edit.ramp_edit(look, META, els)
    assert new.bone.at == "" and new.bone.center == pytest.approx(shown.bone.center + 0.01, abs=1e-5)
    assert new.bone.width == pytest.approx(shown.bone.width, abs=1e-5)


def test_shift_and_stretch_move_peaks_points_and_thresholds_about_the_middle():
    look = Look()
    tf = look.transfer_function
    tf.shift, tf.stretch = 0.05, 2.0
    about = 0.5
    out = placed(look, META)
    assert out.transfer_function.shift == 0.0 and out.transfer_function.stretch == 1.0
    assert out.transfer_function.skin.center == pytest.approx(about + (tf.skin.center - about) * 2 + 0.05)
    assert out.transfer_function.skin.width == pytest.approx(tf.skin.width * 2)
    assert out.levels[0].min_density == pytest.approx(min(1.0, about + (look.levels[0].min_density - about) * 2 + 0.05))
    assert look.levels[0].min_density == Look().levels[0].min_density, "the look itself is unchanged"
