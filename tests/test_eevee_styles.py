# SPDX-License-Identifier: GPL-3.0-or-later
"""The style property tests of ``test_styles`` in EEVEE, at the live preset (``live.LIVE_QUALITY``:
DRAFT within the live froxel budget, as on a 1920x1080 viewport: 2 px froxels, 128 slices, 16 render
samples), on the same phantom and measures, at 192x96.

Where EEVEE differs by design the tolerance says so: a froxel is shaded once over its tile and its
slice, then jittered between render samples and filtered, so band edges and the silhouette are blurred
over a tile or two (toon: fewer pixels sit exactly on a tone; contours: a wider, softer line), and a
screen pattern is sampled per froxel (hatching: the period is kept, the stroke contrast is lower)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mathutils import Vector
from phantom import BONE_CENTRE
from test_styles import Stage, _spearman, base_look, lum, phantom, srgb_to_linear  # noqa: F401  (fixture)

from npr_anatomy_addon import eevee, live

SIZE = (192, 96)


@pytest.fixture
def stage(phantom, tmp_path):  # noqa: F811
    """The phantom at 192x96 (software GL is slow; Cycles' tests use 256x128) with the grid live work gets
    on a 1920x1080 viewport: the live preset within the froxel budget scaled to these pixels (2 px, 128
    slices)."""
    budget = eevee.FROXEL_BUDGET * SIZE[0] * SIZE[1] // (1920 * 1080)
    return Stage(phantom, tmp_path, engine="EEVEE", quality=live.LIVE_QUALITY, size=SIZE, froxel_budget=budget)


def test_eevee_toon_keeps_its_tones_in_nl_order(stage):
    look = base_look(shading="TOON", no_skin=True)
    look.levels[0].toon.thresholds = [0.45, 0.75, 0.92]
    look.levels[0].toon.tones = [0.35, 0.6, 0.8, 1.0]
    px = stage.render(look.validate())
    inside, r = stage.mask(BONE_CENTRE, 0.0, 0.88)
    colour = np.array(look.transfer_function.bone.color) @ np.array([0.2126, 0.7152, 0.0722])
    tone = lum(px)[inside] / colour
    tones = np.array([0.35, 0.6, 0.8, 1.0])
    nearest = np.abs(tone[:, None] - tones[None, :]).min(axis=1)
    # Cycles: 85% within 0.04 of a tone; EEVEE blurs each band edge over about a 2 px froxel
    assert (nearest < 0.06).mean() > 0.6, f"only {(nearest < 0.06).mean():.1%} of pixels sit on a tone"
    assert len({int(np.argmin(np.abs(tones - t))) for t in tone[nearest < 0.06]}) >= 3
    rings = [tone[(r[inside] >= a) & (r[inside] < a + 0.15)].mean() for a in np.arange(0.0, 0.88, 0.15)]
    assert all(b <= a + 0.02 for a, b in zip(rings, rings[1:])), rings
    assert rings[0] > 0.9 and rings[-1] < 0.8


def test_eevee_contours_darken_the_silhouette(stage):
    on = stage.render(base_look(contours=True, no_skin=True))
    off = stage.render(base_look(contours=False, no_skin=True))
    rim, _ = stage.mask(BONE_CENTRE, 0.93, 1.0)
    rim &= off[..., 3] > 200
    core, _ = stage.mask(BONE_CENTRE, 0.0, 0.6)
    assert rim.sum() > 50
    # Cycles: under half the lit rim's luminance; EEVEE's froxels mix the line with the surface inside it
    assert lum(on)[rim].mean() < 0.65 * lum(off)[rim].mean(), "contour line along the silhouette"
    assert lum(off)[rim].mean() > 0.8 * lum(off)[core].mean(), "no line when contours are off"
    assert np.abs(lum(on)[core] - lum(off)[core]).mean() < 0.02, "the interior is untouched"


def test_eevee_hatching_keeps_its_stroke_period_in_shadow(stage):
    sun = stage.add_sun((-1.0, -0.3, 0.0))
    look = base_look(shading="HATCHING", no_skin=True)
    look.levels[0].hatching.spacing = 8.0
    look.lighting.mode, look.lighting.light = "OBJECT", sun.name
    px = stage.render(look.validate())
    e = stage.scene.eevee
    assert (e.volumetric_tile_size, e.volumetric_samples) == ("2", eevee.LIVE_SLICES), "the live grid"
    col, row, rad = stage.disc(BONE_CENTRE)
    L = lum(px)

    def patch(cx, half=16):
        p = L[int(row) - half:int(row) + half, int(cx) - half:int(cx) + half]
        return p - p.mean()

    shadow, lit = patch(col + 0.42 * rad), patch(col - 0.72 * rad, half=6)
    win = np.hanning(shadow.shape[0])[:, None] * np.hanning(shadow.shape[1])[None, :]
    f = np.abs(np.fft.fftshift(np.fft.fft2(shadow * win)))
    f[shadow.shape[0] // 2, shadow.shape[1] // 2] = 0
    iy, ix = np.unravel_index(np.argmax(f), f.shape)
    freq = math.hypot((iy - shadow.shape[0] // 2) / shadow.shape[0], (ix - shadow.shape[1] // 2) / shadow.shape[1])
    assert abs(1 / freq - 8.0) < 8.0 * 0.2, f"stroke period {1 / freq:.1f} px, set 8"
    # Cycles: 5x the lit patch's spread; a 2 px froxel flattens part of each 8 px stroke
    assert shadow.std() > 3 * lit.std(), "no strokes where the light is bright"


def test_eevee_two_tone_hue_moves_from_cool_to_warm_with_light(stage):
    sun = stage.add_sun((-1.0, -0.3, 0.0))
    look = base_look(shading="TWO_TONE", no_skin=True)
    look.levels[0].two_tone.specular = 0.0
    look.lighting.mode, look.lighting.light = "OBJECT", sun.name
    px = stage.render(look.validate())
    col, row, rad = stage.disc(BONE_CENTRE)
    xs = np.arange(int(col - 0.85 * rad), int(col + 0.85 * rad))
    lin = srgb_to_linear(px[int(row), xs, :3])
    warmth = lin[:, 0] - lin[:, 2]
    assert _spearman(xs, warmth) < -0.9, "warm on the lit (left) side, cool on the far side"
    assert warmth[:5].mean() > 0.25 and warmth[-5:].mean() < -0.08
    sun.rotation_euler = Vector((1.0, -0.3, 0.0)).to_track_quat("Z", "Y").to_euler()
    lin2 = srgb_to_linear(stage.render(look)[int(row), xs, :3])
    assert _spearman(xs, lin2[:, 0] - lin2[:, 2]) > 0.9
