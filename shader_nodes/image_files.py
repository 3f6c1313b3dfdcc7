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
# How styles read their images (X-Toon's tone texture, the lit spheres): the nearest texel, in both engines.
# EEVEE shades a volume's material one froxel a fragment, and its "Linear" lookup picks the texture's mip
# level from the derivatives of the lookup's coordinates between neighbouring froxels, whose normals differ
# far more than a surface's neighbouring pixels do: a blurred level changing from one pair of columns to
# the next, stripes across the picture (matcap, CT head, 128², EEVEE DRAFT against Cycles FINAL: 27.6 dB
# Linear, 32.0 dB Closest, Cycles DRAFT 31.2 dB). "Closest" reads the full-size level without derivatives;
# Cycles' picture does not move (68.6 dB between its Linear and Closest renders): the shipped images are
# 256 texels across, finer than the steps of n.l or of a sphere's normal a render resolves.
LOOKUP = "Closest"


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
