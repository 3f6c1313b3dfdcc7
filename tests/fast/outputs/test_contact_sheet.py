# SPDX-License-Identifier: GPL-3.0-or-later
"""A contact sheet: tiles fitted into their cells in reading order, captioned below, over the dark
background; transparent tiles composited over it."""

from __future__ import annotations

import numpy as np
from PIL import Image

from npr_anatomy_addon.outputs.contact_sheet import contact_sheet

BG = (38, 40, 46)


def test_tiles_in_reading_order_fitted_and_captioned(tmp_path):
    colours = [(255, 0, 0), (0, 255, 0), (0, 0, 255)]
    tiles = []
    for i, c in enumerate(colours):
        path = tmp_path / f"{i}.png"
        Image.new("RGBA", (128, 64), (*c, 255)).save(path)  # wide tiles: fitted into 64x64 cells
        tiles.append((f"tile {i}", str(path)))
    out = contact_sheet(tiles, str(tmp_path / "sheet" / "sheet.png"), 64, 2)
    sheet = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert sheet.shape == (2 * (64 + 22), 2 * 64, 3), "2 columns, 2 rows of a cell and its caption"
    centres = [(16, 32), (16, 96), (86 + 16, 32)]  # the fitted tiles are 64x32, at the cell's top
    for (y, x), c in zip(centres, colours):
        assert tuple(sheet[y, x]) == c
    assert tuple(sheet[86 + 16, 96]) == BG, "the fourth cell is empty"
    caption = sheet[64 + 4 : 64 + 20, 0:64]
    assert (np.abs(caption - BG).sum(axis=-1) > 200).any(), "a caption is written under the first tile"


def test_a_transparent_tile_shows_the_background(tmp_path):
    path = tmp_path / "clear.png"
    Image.new("RGBA", (32, 32), (255, 255, 255, 0)).save(path)
    out = contact_sheet([("clear", str(path))], str(tmp_path / "sheet.png"), 32, 1)
    assert tuple(np.asarray(Image.open(out).convert("RGB"))[8, 8]) == BG
