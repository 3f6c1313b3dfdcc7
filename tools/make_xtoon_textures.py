# SPDX-License-Identifier: GPL-3.0-or-later
"""Generate the four X-Toon textures shipped in shader_nodes/textures/ (numpy; 16-bit PNGs: ``tools/texture_png.py``).

    python tools/make_xtoon_textures.py

x (columns, left to right) = n.l from 0 (facing away from the light) to 1 (facing it);
y (rows, bottom to top)    = D from 0 (far side of the scan) to 1 (near side).
Each is a deterministic function, so rerunning rewrites identical files.
"""

from __future__ import annotations

import os

import numpy as np
from texture_png import write_texture

W, H = 256, 128
OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "shader_nodes", "textures")


def _grid():
    x = np.linspace(0.0, 1.0, W)[None, :].repeat(H, 0)
    d = np.linspace(1.0, 0.0, H)[:, None].repeat(W, 1)  # image row 0 is the top = near (D = 1)
    return x, d


def _lerp(a, b, t):
    return np.asarray(a)[None, None, :] * (1 - t[..., None]) + np.asarray(b)[None, None, :] * t[..., None]


def _smoothstep(e0, e1, v):
    t = np.clip((v - e0) / (e1 - e0), 0, 1)
    return t * t * (3 - 2 * t)


def warm_depth():
    """Warm dark-to-cream tones near; far away they fade into a pale blue-grey (aerial perspective)."""
    x, d = _grid()
    tone = _lerp((0.28, 0.12, 0.06), (1.0, 0.93, 0.80), _smoothstep(0.0, 1.0, x))
    haze = np.array((0.72, 0.76, 0.82))
    mix = (1 - d) * 0.75
    return tone * (1 - mix[..., None]) + haze[None, None, :] * mix[..., None]


def charcoal():
    """Grey charcoal: near = four crisp tone bands with paper grain; far = smooth, low contrast, no grain."""
    x, d = _grid()
    rng = np.random.default_rng(7)
    grain = rng.normal(0.0, 1.0, (H, W))
    # a little anisotropic smudging of the grain (paper texture)
    for _ in range(3):
        grain = 0.5 * grain + 0.25 * (np.roll(grain, 1, 1) + np.roll(grain, -1, 1))
    grain /= grain.std()
    bands = np.floor(x * 4.0).clip(0, 3) / 3.0
    smooth = x
    detail = _smoothstep(0.2, 0.9, d)
    base = bands * detail + smooth * (1 - detail)
    contrast = 0.45 + 0.55 * d
    tone = 0.5 + (0.15 + 0.8 * base - 0.5) * contrast
    tone = tone + grain * 0.07 * detail
    return np.repeat(np.clip(tone, 0, 1)[..., None], 3, axis=2)


def cool_warm():
    """Gooch-like blue to orange over n.l; saturation fades with distance."""
    x, d = _grid()
    c = _lerp((0.10, 0.22, 0.70), (1.0, 0.66, 0.22), x)
    grey = c.mean(axis=2, keepdims=True)
    s = (0.35 + 0.65 * d)[..., None]
    return grey + (c - grey) * s


def banded():
    """Three hard ivory bands near; towards the far side the bands blur into a smooth ramp."""
    x, d = _grid()
    out = np.zeros((H, W, 3))
    for r in range(H):
        blur = (1 - d[r, 0]) * 0.25 + 1e-3
        t = sum(_smoothstep(e - blur, e + blur, x[r]) for e in (0.3, 0.65)) / 2.0
        out[r] = _lerp((0.35, 0.30, 0.27), (0.98, 0.95, 0.88), t[None, :])[0]
    return out


TEXTURES = {"warm_depth": warm_depth, "charcoal": charcoal, "cool_warm": cool_warm, "banded": banded}


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, fn in TEXTURES.items():
        write_texture(os.path.join(OUT, f"{name}.png"), fn())
        print(f"wrote {name}.png")


if __name__ == "__main__":
    main()
