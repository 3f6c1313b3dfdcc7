# SPDX-License-Identifier: GPL-3.0-or-later
"""Text metadata in PNG files: added after the image is written, read back; pixels, DPI and the other
chunks kept; not a PNG refused."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image, PngImagePlugin

from npr_anatomy_addon.core.png_metadata import CONFIG_KEY, add_text, read_text


def test_text_is_added_and_read_back_keeping_pixels_dpi_and_other_chunks(tmp_path):
    path = tmp_path / "figure.png"
    pixels = np.random.default_rng(1).integers(0, 255, (24, 32, 4), dtype=np.uint8)
    info = PngImagePlugin.PngInfo()
    info.add_text("Note", "from Blender")
    Image.fromarray(pixels).save(path, pnginfo=info, dpi=(300, 300))
    config = "[look]\n" + "x = 1\n" * 400  # longer than Blender's 768-character stamp
    add_text(path, CONFIG_KEY, config)
    add_text(path, "npr_anatomy_job", "key-1")
    add_text(path, "npr_anatomy_job", "key-2")  # replaced, not added twice
    text = read_text(path)
    assert text == {"Note": "from Blender", CONFIG_KEY: config, "npr_anatomy_job": "key-2"}
    with Image.open(path) as im:
        assert np.array_equal(np.asarray(im), pixels)
        assert tuple(round(d) for d in im.info["dpi"]) == (300, 300)
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"], "no temporary left"


def test_not_a_png_is_refused(tmp_path):
    path = tmp_path / "figure.jpg"
    Image.new("RGB", (8, 8)).save(path, format="JPEG")
    with pytest.raises(ValueError, match="not a PNG file"):
        add_text(path, CONFIG_KEY, "x")
