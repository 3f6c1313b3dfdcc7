# SPDX-License-Identifier: GPL-3.0-or-later
"""Generate the six lit spheres (matcaps) shipped in shader_nodes/textures/ (numpy; written as 16-bit
PNGs by ``tools/texture_png.py``).

    python tools/make_matcaps.py

A lit sphere is a picture of a shaded sphere seen from the camera: the pixel at (x, y) (x to the right,
y up, both -1..1 across the image) shows the sphere where its normal is (x, y, sqrt(1 - x^2 - y^2)) in
camera space. The MATCAP style looks each sample's colour up there (Sloan et al. 2001). Outside the
disc each image repeats the rim's colour, so a lookup at |n| = 1 is never the background.
Each is a deterministic function (fixed seeds), so rerunning rewrites identical files.
"""

from __future__ import annotations

import os

import numpy as np
from texture_png import write_texture

N = 256
OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "shader_nodes", "textures")
KEY = np.array([-0.45, 0.55, 0.70])  # the key light: upper left, in front
KEY = KEY / np.linalg.norm(KEY)


def _normals():
    """(nx, ny, nz) of every pixel; pixels outside the disc take the rim's normal."""
    c = (np.arange(N) + 0.5) / N * 2.0 - 1.0
    x = c[None, :].repeat(N, 0)
    y = -c[:, None].repeat(N, 1)  # image row 0 is the top: y = +1
    r = np.hypot(x, y)
    scale = np.where(r > 0.999, 0.999 / np.maximum(r, 1e-9), 1.0)
    x, y = x * scale, y * scale
    z = np.sqrt(np.clip(1.0 - x * x - y * y, 0.0, 1.0))
    return x, y, z


def _lerp(a, b, t):
    t = np.asarray(t)[..., None]
    return np.asarray(a)[None, None, :] * (1 - t) + np.asarray(b)[None, None, :] * t


def _smoothstep(e0, e1, v):
    t = np.clip((v - e0) / (e1 - e0), 0, 1)
    return t * t * (3 - 2 * t)


def _lambert(x, y, z, light=KEY):
    return np.clip(x * light[0] + y * light[1] + z * light[2], 0.0, 1.0)


def _grain(seed, smooth=2, stretch=(1, 1)):
    rng = np.random.default_rng(seed)
    g = rng.normal(0.0, 1.0, (N, N))
    for _ in range(smooth):
        g = 0.4 * g + 0.15 * (
            np.roll(g, stretch[0], 1)
            + np.roll(g, -stretch[0], 1)
            + np.roll(g, stretch[1], 0)
            + np.roll(g, -stretch[1], 0)
        )
    return g / g.std()


def pencil():
    """Graphite on white paper: diagonal strokes that get denser in shadow, paper grain, a darker rim."""
    x, y, z = _normals()
    d = _lambert(x, y, z)
    tone = 0.15 + 0.85 * _smoothstep(0.0, 0.9, d)
    u = (np.arange(N)[None, :] + np.arange(N)[:, None]) / 9.0  # 45 degree strokes, 9 px apart
    strokes = 0.5 + 0.5 * np.sin(u * 2 * np.pi + 0.8 * _grain(3, 3, (2, 2)))
    ink = np.clip((1 - tone) * 1.8 - strokes * 0.6, 0, 1)
    rim = _smoothstep(0.35, 0.0, z) * 0.55
    v = 1.0 - np.clip(ink * 0.8 + rim, 0, 0.78) + 0.03 * _grain(5, 1)
    return _lerp((0.16, 0.16, 0.18), (0.97, 0.96, 0.93), np.clip(v, 0, 1))


def ink_wash():
    """Sumi-e: soft, wet grey washes in three loose bands, pale paper in the light, a dark pooled edge."""
    x, y, z = _normals()
    d = _lambert(x, y, z)
    g = 0.05 * _grain(11, 8, (2, 2))
    bands = sum(_smoothstep(e - 0.08, e + 0.08, d + g) for e in (0.25, 0.5, 0.78)) / 3.0
    pool = _smoothstep(0.22, 0.0, z) * 0.35
    v = np.clip(0.18 + 0.8 * bands - pool, 0, 1)
    return _lerp((0.08, 0.09, 0.11), (0.96, 0.95, 0.91), v)


def chalk_on_dark():
    """White chalk on a blackboard: a bright, broken lit side, little in the dark, a thin chalk rim."""
    x, y, z = _normals()
    d = _lambert(x, y, z)
    grit = _grain(17, 3, (3, 1))
    cover = _smoothstep(0.15, 0.9, d) + 0.18 * grit
    rim = _smoothstep(0.18, 0.02, z) * (0.55 + 0.2 * grit)
    v = np.clip(np.maximum(cover, rim), 0, 1)
    return _lerp((0.09, 0.12, 0.11), (0.93, 0.93, 0.88), v)


def clay():
    """Warm terracotta clay: soft wrapped diffuse light, a broad dull sheen, warm bounce from below."""
    x, y, z = _normals()
    wrap = np.clip((x * KEY[0] + y * KEY[1] + z * KEY[2] + 0.35) / 1.35, 0, 1)
    base = _lerp((0.22, 0.10, 0.07), (0.86, 0.52, 0.38), wrap**1.3)
    bounce = _smoothstep(0.0, -0.9, y)[..., None] * np.array((0.10, 0.05, 0.02))[None, None, :]
    h = KEY + np.array([0.0, 0.0, 1.0])
    h = h / np.linalg.norm(h)
    sheen = np.clip(x * h[0] + y * h[1] + z * h[2], 0, 1) ** 12 * 0.22
    return base + bounce + sheen[..., None]


def metal():
    """Polished steel: the reflected environment (bright sky above a dark horizon band, warm ground below)."""
    x, y, z = _normals()
    ry = 2 * z * y  # reflection of the view ray (0, 0, 1) about n, y component
    sky = _lerp((0.55, 0.6, 0.66), (0.95, 0.97, 1.0), _smoothstep(0.0, 0.9, ry))
    ground = _lerp((0.30, 0.27, 0.24), (0.10, 0.09, 0.09), _smoothstep(0.0, -0.8, ry))
    env = np.where((ry >= 0)[..., None], sky, ground)
    horizon = np.exp(-(((ry + 0.05) / 0.07) ** 2))[..., None] * -0.35
    h = KEY + np.array([0.0, 0.0, 1.0])
    h = h / np.linalg.norm(h)
    spec = np.clip(x * h[0] + y * h[1] + z * h[2], 0, 1) ** 90 * 1.0
    fres = 0.25 * (1 - z) ** 3
    return env + horizon + spec[..., None] + fres[..., None]


def warm_cool():
    """The illustrator's warm-lit / cool-shadow sphere (Gooch et al. 1998), with a soft highlight."""
    x, y, z = _normals()
    t = (1 + x * KEY[0] + y * KEY[1] + z * KEY[2]) / 2
    base = _lerp((0.20, 0.30, 0.62), (0.98, 0.74, 0.42), _smoothstep(0.1, 0.95, t))
    h = KEY + np.array([0.0, 0.0, 1.0])
    h = h / np.linalg.norm(h)
    spec = np.clip(x * h[0] + y * h[1] + z * h[2], 0, 1) ** 40 * 0.5
    return base + spec[..., None]


SPHERES = {
    "pencil": pencil,
    "ink_wash": ink_wash,
    "chalk_on_dark": chalk_on_dark,
    "clay": clay,
    "metal": metal,
    "warm_cool": warm_cool,
}


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, fn in SPHERES.items():
        write_texture(os.path.join(OUT, f"matcap_{name}.png"), fn())
        print(f"wrote matcap_{name}.png")


if __name__ == "__main__":
    main()
