# SPDX-License-Identifier: GPL-3.0-or-later
"""The style property tests of ``test_styles`` (their measures: ``support.stage``) in EEVEE, at the
live preset (``live.LIVE_QUALITY``: DRAFT within the live froxel budget, as on a 1920x1080 viewport:
2 px froxels, 128 slices, 16 render samples), on the same phantom and measures, at 192x96.

Where EEVEE differs by design the tolerance says so: a froxel is shaded once over its tile and its
slice, then jittered between render samples and filtered, so band edges and the silhouette are blurred
over a tile or two (toon: fewer pixels sit exactly on a tone; contours: a wider, softer line), and a
screen pattern is sampled per froxel (hatching: the period is kept, the stroke contrast is lower)."""

from __future__ import annotations

import numpy as np
import pytest
from mathutils import Vector
from support.phantom import write_phantom
from support.stage import (
    TOON_TONES,
    Stage,
    _spearman,
    contour_renders,
    hatch_measures,
    sun_look,
    toon_measures,
    warmth_across,
)

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.render import eevee, live
from npr_anatomy_addon.volume.pipeline import prepare_volume

SIZE = (192, 96)


@pytest.fixture(scope="module")
def phantom(tmp_path_factory):
    d = tmp_path_factory.mktemp("phantom")
    return prepare_volume(write_phantom(d / "phantom.mha"), ImportSettings(), d / "cache")


@pytest.fixture
def stage(phantom, tmp_path):
    """The phantom at 192x96 (software GL is slow; Cycles' tests use 256x128) with the grid live work gets
    on a 1920x1080 viewport: the live preset within the froxel budget scaled to these pixels (2 px, 128
    slices)."""
    budget = eevee.FROXEL_BUDGET * SIZE[0] * SIZE[1] // (1920 * 1080)
    return Stage(phantom, tmp_path, engine="EEVEE", quality=live.LIVE_QUALITY, size=SIZE, froxel_budget=budget)


def test_eevee_toon_keeps_its_tones_in_nl_order(stage):
    tone, nearest, rings = toon_measures(stage)
    # Cycles: 85% within 0.04 of a tone; EEVEE blurs each band edge over about a 2 px froxel
    assert (nearest < 0.06).mean() > 0.6, f"only {(nearest < 0.06).mean():.1%} of pixels sit on a tone"
    assert len({int(np.argmin(np.abs(TOON_TONES - t))) for t in tone[nearest < 0.06]}) >= 3
    assert all(b <= a + 0.02 for a, b in zip(rings, rings[1:])), rings
    assert rings[0] > 0.9 and rings[-1] < 0.8


def test_eevee_contours_darken_the_silhouette(stage):
    on, off, rim, core = contour_renders(stage)
    assert rim.sum() > 50
    # Cycles: under half the lit rim's luminance; EEVEE's froxels mix the line with the surface inside it
    assert on[rim].mean() < 0.65 * off[rim].mean(), "contour line along the silhouette"
    assert off[rim].mean() > 0.8 * off[core].mean(), "no line when contours are off"
    # Cycles: no pixel moves by 0.02; EEVEE: on average (a froxel or two next to the line moves)
    assert np.abs(on[core] - off[core]).mean() < 0.02, "the interior is untouched"


def _sun_look(stage, shading):
    """``sun_look`` with the sun's shadows off: the looks light the scan in the shader, and EEVEE's
    shadow maps only cost software GL time."""
    look, sun = sun_look(stage, shading)
    sun.data.use_shadow = False
    return look, sun


def test_eevee_hatching_keeps_its_stroke_period_in_shadow(stage):
    look, _ = _sun_look(stage, "HATCHING")
    look.levels[0].hatching.spacing = 8.0
    period, shadow, lit = hatch_measures(stage, stage.render(look.validate()))
    e = stage.scene.eevee
    assert (e.volumetric_tile_size, e.volumetric_samples) == ("2", eevee.LIVE_SLICES), "the live grid"
    assert abs(period - 8.0) < 8.0 * 0.2, f"stroke period {period:.1f} px, set 8"
    # Cycles: 5x the lit patch's spread; a 2 px froxel flattens part of each 8 px stroke
    assert shadow > 3 * lit, "no strokes where the light is bright"


def test_eevee_two_tone_hue_moves_from_cool_to_warm_with_light(stage):
    look, sun = _sun_look(stage, "TWO_TONE")
    look.levels[0].two_tone.specular = 0.0
    xs, warmth = warmth_across(stage, stage.render(look.validate()))
    assert _spearman(xs, warmth) < -0.9, "warm on the lit (left) side, cool on the far side"
    # Cycles: above 0.3 and under -0.1 at the ends; EEVEE's froxels average the rim with its neighbours
    assert warmth[:5].mean() > 0.25 and warmth[-5:].mean() < -0.08
    sun.rotation_euler = Vector((1.0, -0.3, 0.0)).to_track_quat("Z", "Y").to_euler()
    assert _spearman(*warmth_across(stage, stage.render(look))) > 0.9
