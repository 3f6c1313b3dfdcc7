# SPDX-License-Identifier: GPL-3.0-or-later
"""Image files styles use: where the shipped textures are, and whether a file is an image we accept.
Pure (Pillow), no Blender: the look-file checks (``npr_anatomy_addon.look.image_refs``) and the material's
image loading (``images``) share it."""

from __future__ import annotations

import os

from PIL import Image, UnidentifiedImageError

from .schema import LookError

TEXTURE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "textures")
MAX_SIDE = 16384  # pixels per side of a texture image
MAX_FILE_BYTES = 256 << 20


def check_image(path: str, key: str, square: bool = False) -> None:
    """LookError unless ``path`` is an image file Pillow decodes, at most MAX_SIDE pixels a side (and
    square, with ``square``: a lit sphere)."""
    if not os.path.isfile(path):
        raise LookError(f"{key}: image {path} not found")
    if os.path.getsize(path) > MAX_FILE_BYTES:
        raise LookError(f"{key}: {path} is over {MAX_FILE_BYTES >> 20} MB: not a texture image")
    try:
        with Image.open(path) as img:
            w, h = img.size
            img.verify()
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError, Image.DecompressionBombError) as exc:
        raise LookError(f"{key}: {path} is not an image file that can be read ({exc.__class__.__name__})") from None
    if not (1 <= w <= MAX_SIDE and 1 <= h <= MAX_SIDE):
        raise LookError(f"{key}: {path} is {w}x{h} pixels; a texture has 1 to {MAX_SIDE} a side")
    if square and w != h:
        raise LookError(f"{key}: {path} is {w}x{h} pixels; a lit sphere is a square image of a sphere")
