# SPDX-License-Identifier: GPL-3.0-or-later
"""Images that styles look up (the X-Toon tone textures): shipped ones by name, the user's by path."""

from __future__ import annotations

import os

import bpy

TEXTURE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "textures")


def texture_path(texture: str) -> str:
    """The file of a shipped texture's name, or the user's path (``//`` = beside the .blend)."""
    if os.sep not in texture and "/" not in texture and "." not in texture:
        return os.path.join(TEXTURE_DIR, f"{texture}.png")
    return bpy.path.abspath(texture)


def load_image(texture: str) -> bpy.types.Image:
    """The image for a texture name (shipped) or path (the user's); loaded once, packed."""
    path = texture_path(texture)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"X-Toon texture not found: {path}")
    img = bpy.data.images.load(path, check_existing=True)
    img.colorspace_settings.name = "sRGB"
    if img.packed_file is None:
        img.pack()   # travels with the .blend
    return img
