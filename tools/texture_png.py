# SPDX-License-Identifier: GPL-3.0-or-later
"""Write a shipped texture (the lit spheres, the X-Toon textures) as a 16-bit RGB PNG.

Blender loads a 16-bit PNG into a float buffer, which Cycles keeps as a half-float texture; an 8-bit
PNG stays bytes, converted and linearised at every lookup. Measured on the three-sphere style transfer
function (``bench/bench_work.py``: 1516 -> 1488 instructions per evaluation; ``bench_styles.py``'s wall
ratio 1.32-1.33 -> 1.25-1.31 in one interleaved run). Pillow cannot write 16-bit RGB PNGs, so this uses
the OpenImageIO bundled with Blender's Python module (``outputs.exr_layers.oiio_module``).
"""

from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from npr_anatomy_addon.outputs.exr_layers import oiio_module  # noqa: E402


def write_texture(path: str, rgb: np.ndarray) -> None:
    """``rgb``: (rows, columns, 3) in 0..1, row 0 the top (sRGB-encoded, as the styles load it)."""
    oiio = oiio_module()
    data = (np.clip(rgb, 0.0, 1.0) * 65535.0 + 0.5).astype(np.uint16)
    h, w = data.shape[:2]
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, oiio.ImageSpec(w, h, 3, oiio.UINT16)):
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    ok = out.write_image(np.ascontiguousarray(data))
    out.close()
    if not ok:
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
