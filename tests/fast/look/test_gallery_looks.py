# SPDX-License-Identifier: GPL-3.0-or-later
"""The galleries' looks, without Blender: every panel a valid look that differs from the others, the
label looks parse, and the shipped sample configs are what the style builder makes."""

from __future__ import annotations

import os

from support.paths import ROOT

from npr_anatomy_addon.look import config_files, gallery_looks
from npr_anatomy_addon.look.model import Look


def test_every_style_and_filter_panel_is_its_own_valid_look():
    panels = gallery_looks.style_panels()
    assert len(panels) >= 12
    looks = [look.validate().to_dict() for _, look in panels]
    assert len({repr(d) for d in looks}) == len(looks), "no two panels alike"
    for caption, overrides, look in gallery_looks.filter_panels():
        look.validate()
        assert caption and isinstance(overrides, dict)


def test_label_looks_parse_and_name_their_labels():
    for caption, look, camera in gallery_looks.LABEL_PANELS:
        parsed = Look.from_dict(look)
        assert any(lv.labels for lv in parsed.levels), caption
    levels = gallery_looks.organ_levels()["levels"]
    assert [lv["labels"] for lv in levels] == ["liver", "kidney_*", "spleen"]


def test_the_shipped_toon_config_is_the_style_builders_look():
    shipped = config_files.load(os.path.join(ROOT, "sample_configs", "toon_bone.toml"), need_scan=False).look
    built = gallery_looks.style_look("TOON", True)
    assert shipped.levels[0].shading == built.levels[0].shading == "TOON"
    assert shipped.levels[0].contours.enabled == built.levels[0].contours.enabled
