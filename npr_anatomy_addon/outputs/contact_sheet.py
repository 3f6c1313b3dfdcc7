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


def side_by_side(images: list, output: str, background: tuple = (255, 255, 255)) -> str:
    """The PNGs ``images`` next to each other at ``output``, over ``background`` (their own size, centred in
    height)."""
    tiles = [Image.open(p).convert("RGBA") for p in images]
    sheet = Image.new("RGBA", (sum(t.width for t in tiles), max(t.height for t in tiles)), (*background, 255))
    x = 0
    for t in tiles:
        sheet.alpha_composite(t, (x, (sheet.height - t.height) // 2))
        x += t.width
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    sheet.convert("RGB").save(output, optimize=True)
    return output
