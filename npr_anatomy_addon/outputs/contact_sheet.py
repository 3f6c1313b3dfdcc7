# SPDX-License-Identifier: GPL-3.0-or-later
"""A contact sheet: captioned tiles on one image (the galleries, a batch's overview). Pure (Pillow)."""

from __future__ import annotations

import os

from PIL import Image, ImageDraw


def contact_sheet(tiles: list, output: str, size: int, columns: int) -> str:
    """A sheet at ``output`` of ``tiles`` [(caption, png)], each fitted into ``size`` x ``size`` over a dark
    background, captioned below."""
    rows = (len(tiles) + columns - 1) // columns
    label = 22
    sheet = Image.new("RGB", (columns * size, rows * (size + label)), (38, 40, 46))
    draw = ImageDraw.Draw(sheet)
    for i, (caption, path) in enumerate(tiles):
        x, y = (i % columns) * size, (i // columns) * (size + label)
        tile = Image.open(path).convert("RGBA")
        tile.thumbnail((size, size))
        bg = Image.new("RGBA", tile.size, (38, 40, 46, 255))
        sheet.paste(Image.alpha_composite(bg, tile).convert("RGB"), (x + (size - tile.width) // 2, y))
        draw.text((x + 6, y + size + 4), caption, fill=(225, 225, 225))
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    sheet.save(output, optimize=True)
    return output
