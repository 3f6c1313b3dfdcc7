# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad look files, without Blender: the images a look names resolve against its own folder and stay inside it."""

from __future__ import annotations

import pytest
from PIL import Image
from support.look_files import xtoon_look

from npr_anatomy_addon.core.errors import LookError
from npr_anatomy_addon.look import config_files as config


def test_look_images_resolve_against_the_look_folder_and_stay_inside(tmp_path, monkeypatch):
    looks = tmp_path / "looks"
    (looks / "tones").mkdir(parents=True)
    Image.new("RGB", (64, 32), (200, 100, 50)).save(looks / "tones" / "mine.png")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # not the working folder: the look's own
    ill = config.load(xtoon_look(looks, "tones/mine.png"), need_scan=False)
    assert ill.look.levels[0].xtoon.texture == str(looks / "tones" / "mine.png")
    # saved again, the path is relative to the new look's folder
    config.save(ill, looks / "again.toml")
    assert 'texture = "tones/mine.png"' in (looks / "again.toml").read_text()
    Image.new("RGB", (8, 8)).save(tmp_path / "private.png")
    outside = xtoon_look(looks, str(tmp_path / "private.png"))
    with pytest.raises(LookError, match="outside its own folder"):
        config.load(outside, need_scan=False)
    ill = config.load(outside, need_scan=False, allow_outside=True)
    assert ill.look.levels[0].xtoon.texture == str(tmp_path / "private.png")
    (looks / "link.png").symlink_to(tmp_path / "private.png")  # a link out of the folder is outside too
    with pytest.raises(LookError, match="outside its own folder"):
        config.load(xtoon_look(looks, "link.png"), need_scan=False)
