# SPDX-License-Identifier: GPL-3.0-or-later
"""Which voxels a look shows (what the camera frames), on small arrays: the transfer function's opacity
above the threshold, a level's own opacity and opacity scale, label levels by their labels and
``density_from``, hidden labels clear, sparse specks dropped; and the points' outline keeps every extreme."""

from __future__ import annotations

import numpy as np

from npr_anatomy_addon.look.levels import LevelStyle
from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.look.transfer import Peak
from npr_anatomy_addon.volume import visible


def _look(**tf) -> Look:
    look = Look()
    for name, peak in tf.items():
        setattr(look.transfer_function, name, peak)
    return look.validate()


def test_the_transfer_functions_opacity_decides_and_a_hidden_skin_hides():
    density = np.array([0.0, 0.3, 0.74, 0.99], np.float32)
    shown = visible.extinction(Look().validate(), density, None, {}) >= visible.THRESHOLD
    assert shown.tolist() == [False, True, True, True]  # air clear; skin, bone, enamel shown
    no_skin = _look(skin=Peak(0.30, 0.10, 0.0, (1, 1, 1)))
    assert (visible.extinction(no_skin, density, None, {}) >= visible.THRESHOLD).tolist() == [False, False, True, True]


def test_a_levels_own_opacity_and_scale():
    look = Look().validate()
    look.levels[1].opacity_scale = 0.0  # the skin level (densities below bone) drawn clear
    density = np.array([0.3, 0.74], np.float32)
    assert (visible.extinction(look, density, None, {}) >= visible.THRESHOLD).tolist() == [False, True]


def test_label_levels_show_their_labels_and_hidden_labels_are_clear():
    names = {1: "liver", 2: "spleen", 3: "vertebrae_L1"}
    look = _look(
        skin=Peak(0.30, 0.10, 0.0, (1, 1, 1)),
        bone=Peak(0.74, 0.46, 0.0, (1, 1, 1)),
        other=Peak(0.985, 0.015, 0.0, (1, 1, 1)),
    )
    look.levels = [
        LevelStyle(name="organs", labels="liver | spleen", own_colour=True, opacity=0.8),
        LevelStyle(name="rest", min_density=0.0),
    ]
    look.labels.hidden = "spleen"
    look.validate()
    ids = np.array([0, 1, 2, 3], np.int32)
    density = np.full(4, 0.4, np.float32)
    assert (visible.extinction(look, density, ids, names) >= visible.THRESHOLD).tolist() == [False, True, False, False]


def test_specks_are_dropped_and_the_outline_keeps_the_extremes():
    mask = np.zeros((16, 16, 16), bool)
    mask[4:12, 4:12, 4:12] = True  # the subject
    mask[0, 15, 15] = True  # one stray voxel
    kept = visible.without_specks(mask)
    assert kept[4:12, 4:12, 4:12].all() and not kept[0, 15, 15]
    pts = np.random.default_rng(1).normal(size=(20000, 3))
    out = visible.outline(pts)
    assert len(out) < 2000
    for axis in range(3):
        assert out[:, axis].max() == pts[:, axis].max() and out[:, axis].min() == pts[:, axis].min()
