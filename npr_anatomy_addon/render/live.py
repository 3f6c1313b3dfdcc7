# SPDX-License-Identifier: GPL-3.0-or-later
"""The live engine: the scene set up for working in the viewport (Material Preview and Rendered views).

Blender 5 shares a scene's EEVEE volume settings (froxel tile, slices, depth range) between the viewport
and renders; only the samples are kept apart (``taa_samples`` / ``taa_render_samples``, Cycles'
``preview_samples`` / ``samples``, ``volume_preview_step_rate``). Live work gets the ``LIVE_QUALITY``
preset in the chosen engine, with the viewport's samples and denoising equal to the render's, so the
viewport shows what F12 renders.
*Render Illustration* renders with the look's own engine and quality and puts the live settings back.
"""

from __future__ import annotations

from typing import Any

import bpy

from . import eevee
from . import engine as render

LIVE_QUALITY = "DRAFT"
ENGINES = (
    (
        "EEVEE",
        "EEVEE",
        "Real time on a GPU: volumes on a froxel grid (the DRAFT preset, within the "
        "live froxel budget: 2 px froxels at 1920x1080)",
    ),
    ("CYCLES", "Cycles", "Path tracing, exact per pixel (the DRAFT preset, denoised); slower to refine"),
)
PROP = "npr_anatomy_live_engine"


def live_engine(scene: bpy.types.Scene) -> str:
    """The scene's live engine ("EEVEE" unless the panel's switch says otherwise)."""
    return getattr(scene, PROP, "EEVEE")


def configure_live(
    scene: bpy.types.Scene, obj: bpy.types.Object | None = None, engine: str | None = None, look: Any = None
) -> bpy.types.Scene:
    """Set ``scene`` for live work in ``engine`` (default: its live engine) at ``LIVE_QUALITY`` for
    ``obj``'s ``look``: the render settings (EEVEE's froxel grid within ``eevee.FROXEL_BUDGET`` at the
    scene's resolution), and the viewport's samples and denoising equal to them."""
    engine = engine or live_engine(scene)
    render.configure_render(scene, obj, LIVE_QUALITY, engine, look, froxel_budget=eevee.FROXEL_BUDGET)
    c = scene.cycles
    c.preview_samples = c.samples
    c.volume_preview_step_rate = c.volume_step_rate
    c.use_preview_adaptive_sampling = c.use_adaptive_sampling
    c.use_preview_denoising = c.use_denoising
    if c.use_denoising:
        c.preview_denoiser = "OPENIMAGEDENOISE"
        c.preview_denoising_input_passes = "RGB"
        c.preview_denoising_prefilter = "NONE"
        c.preview_denoising_quality = c.denoising_quality
    return scene


def settings(scene: bpy.types.Scene) -> dict:
    """What live work and renders read from ``scene``: engine, samples, froxel grid (for tests and reports)."""
    e, c = scene.eevee, scene.cycles
    return {
        "engine": scene.render.engine,
        "cycles_samples": c.samples,
        "cycles_preview_samples": c.preview_samples,
        "taa_render": e.taa_render_samples,
        "taa_viewport": e.taa_samples,
        "tile": e.volumetric_tile_size,
        "slices": e.volumetric_samples,
    }
