# SPDX-License-Identifier: GPL-3.0-or-later
"""Images that styles look up (X-Toon tone textures, lit spheres): shipped ones by name, the user's by path."""

from __future__ import annotations

import os

import bpy

from .image_files import TEXTURE_DIR, check_image


def texture_path(texture: str) -> str:
    """The file of a shipped texture's name, or the user's path (``//`` = beside the .blend)."""
    if os.sep not in texture and "/" not in texture and "." not in texture:
        return os.path.join(TEXTURE_DIR, f"{texture}.png")
    return bpy.path.abspath(texture)


def load_image(texture: str, what: str = "texture", square: bool = False) -> bpy.types.Image:
    """The image for a texture name (shipped) or path (the user's); loaded once. Shipped textures are
    packed (the .blend does not depend on where the extension is installed); the user's images stay
    linked by path and are never packed silently (File > External Data > Pack Resources packs them)."""
    path = texture_path(texture)
    shipped = os.path.dirname(path) == TEXTURE_DIR
    if not shipped:
        check_image(path, what, square)  # an image Pillow reads, of sane size (not any file)
    img = bpy.data.images.load(path, check_existing=True)
    # fake-bpy-module: colorspace_settings Optional, its name an enum of "NONE" only (the colour spaces are dynamic)
    img.colorspace_settings.name = "sRGB"  # pyright: ignore[reportAttributeAccessIssue, reportOptionalMemberAccess]
    if shipped and img.packed_file is None:
        img.pack()
    return img
