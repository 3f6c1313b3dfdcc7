# SPDX-License-Identifier: GPL-3.0-or-later
"""Text metadata in PNG files (compressed iTXt chunks) through Pillow's ``PngInfo``.

Blender's own stamp "Note" is cut at 768 characters, so the config an image was made from is
added after Blender wrote the file. Pillow travels in the extension zip as a wheel.
"""

from __future__ import annotations

import os

from PIL import Image, PngImagePlugin

from .files import replaced_atomically

CONFIG_KEY = "npr_anatomy_config"


def add_text(path: str, key: str, text: str) -> None:
    """Add a compressed iTXt chunk ``key`` = ``text`` (keeping the pixels, the DPI and any other
    text chunks); the file is replaced atomically through a uniquely named temporary file."""
    path = os.fspath(path)
    with Image.open(path) as im:
        if im.format != "PNG":
            raise ValueError(f"{path}: not a PNG file")
        im.load()
        info = PngImagePlugin.PngInfo()
        for k, v in im.text.items():
            if k != key:
                info.add_itxt(k, v)
        info.add_itxt(key, text, zip=True)
        extra = {"dpi": im.info["dpi"]} if "dpi" in im.info else {}
        with replaced_atomically(path, ".png") as tmp:
            im.save(tmp, format="PNG", pnginfo=info, **extra)


def read_text(path: str) -> dict:
    """All tEXt/iTXt/zTXt chunks of a PNG as {key: text}."""
    with Image.open(os.fspath(path)) as im:
        im.load()
        return {k: str(v) for k, v in im.text.items()}
