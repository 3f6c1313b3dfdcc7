# SPDX-License-Identifier: GPL-3.0-or-later
"""EEVEE's volume settings: the froxel grid a quality asks for, what it costs a GPU (its froxels per
frame) and the budget live work keeps to.

EEVEE evaluates a volume's shader once per froxel -- a cell ``volumetric_tile_size`` pixels square and
one of ``volumetric_samples`` slices deep -- and jitters the cells between its render (TAA) samples.
Measured against Cycles (``bench/bench_eevee.py``, docs/user/eevee.md): the tile matters most once there
are enough slices (2 px tiles blur the contours and band edges, drawn a pixel or two wide, for 5-7 dB),
then the depth the slices span and their count (a froxel's one shading point lies anywhere in its slice:
deep inside the tissue where the gradient's normals are noise, a dark, grainy picture): renders fit the
slices to the scan's tissue as their camera sees it (:func:`fitted_range`; the brain MRI at 1 px and 96
slices, 128²: 25.8 dB with EEVEE's own range, the volume objects' boxes, 29.0 dB fitted), live work
keeps EEVEE's own range (the viewport's view is not the camera's); then 8-16 render samples. Volume
shadows and lights add nothing to an emission-absorption look.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import bpy
from mathutils import Vector

from ..scene.camera import world_bounds
from ..scene.scan_object import is_scan

TILES = (1, 2, 4, 8, 16)  # the tile sizes EEVEE offers (pixels)
# Froxels per frame that live work keeps to: 1920x1080 at 2 px tiles and 128 slices (66 million). EEVEE
# keeps about 40 bytes per froxel (its volume module: three 11-11-10 property textures, two half floats,
# scattering and extinction for this frame and the last, the integrated pair): 2.7 GB, inside an 8 GB
# GPU; reading and writing them about twice a frame is ~5 GB of traffic, 5-7 ms at a current GPU's
# 0.7-1 TB/s, and the material (Cycles counts ~1300 CPU instructions per evaluation, bench/bench_work.py;
# take the compiled GPU shader to be of that order) ~3-6 ms at a few tens of TFLOPS: inside 33 ms
# (30 fps) with the rest of the frame. An estimate from those figures, not a measurement:
# bench/bench_gpu.py measures it where a GPU is lent.
LIVE_SLICES = 128
FROXEL_BUDGET = 1920 // 2 * (1080 // 2) * LIVE_SLICES


# What EEVEE DRAFT draws short of Cycles DRAFT's closeness to Cycles FINAL (dB short, 128²,
# bench/bench_eevee.py, docs/user/eevee.md), and why: the panel says so where EEVEE is the live engine.
# Hatching's strokes are drawn in screen pixels, a froxel's shading is jittered over its pixel: two or four
# times the render samples (a style's ``eevee_samples``) lift it 0.2-0.3 dB and level off short of Cycles
# DRAFT; 256 slices do not help. X-Toon is not
# here: with twice the render samples (its ``eevee_samples``) it is above Cycles DRAFT on the bone and on
# a translucent skin; the lit spheres, read at the nearest texel (``shader_nodes.image_files.LOOKUP``), are.
SHORT_ON_FROXELS = {
    "HATCHING": ("Hatching", 0.3, "strokes in screen pixels, on froxels"),
}
# Looks whose Cycles FINAL, at one voxel's step, shares a bias with Cycles DRAFT that EEVEE's slices do not:
# thin surfaces whose step the look holds at one voxel (``render.max_step`` at its least, 1: Cycles DRAFT
# then steps as FINAL does; the brain MRI's gyri), and label levels (soft label edges that steps of a voxel
# or more skip over; the abdomen CT's liver). A look whose FINAL steps half a voxel (``render.final_step``
# 0.5, as the shipped brain MRI and label looks do) is converged in depth, and EEVEE DRAFT is closer to it
# than Cycles DRAFT: no note.
SHORT_LOOKS = (
    (
        lambda look: look.render.max_step <= 1.0 and look.render.final_step >= 1.0,
        "Thin surfaces",
        3.4,
        "against FINAL's one-voxel steps; a Final Step of 0.5 converges them",
    ),
    (
        lambda look: any(lv.labels for lv in look.levels) and look.render.final_step >= 1.0,
        "Label levels",
        1.3,
        "against FINAL's one-voxel steps over soft label edges; a Final Step of 0.5 converges them",
    ),
)


def froxel_note(look: Any) -> str:
    """One line for the panel: what of the look EEVEE draws short of Cycles DRAFT (the first, by how
    much), or "" when nothing is."""
    short = [SHORT_ON_FROXELS[lv.shading] for lv in look.levels if lv.shading in SHORT_ON_FROXELS]
    short += [(name, db, why) for test, name, db, why in SHORT_LOOKS if test(look)]
    if not short:
        return ""
    name, db, why = short[0]
    return f"{name} in EEVEE: {db:.1f} dB short of Cycles DRAFT ({why})"


def configure(scene: bpy.types.Scene, preset: dict, look: Any = None, quality: str = "FINAL", budget: int = 0) -> None:
    """EEVEE's settings of a quality ``preset`` (a row of ``render.QUALITY``), for render and viewport
    alike (the viewport's samples are the render's: the viewport is the render). Styles drawn in screen
    pixels (``needs`` "pixel_exact": hatching) get 1 px froxels at FINAL and at most 2 px below. ``budget``
    (froxels per frame, 0 = none): the slices drop to ``LIVE_SLICES``, then the tile doubles, until the
    grid at the scene's resolution fits it."""
    e = scene.eevee
    # the look's sample factor (thin surfaces, strokes) scales the render samples as it does Cycles': the
    # froxels' jitter between them is what resolves what is thinner than a froxel (brain MRI's gyri, 128²:
    # 16 samples 31.4 dB, 64 samples 32.6 dB against Cycles FINAL; 256 slices instead of 192: 31.1 dB)
    factor = 1.0 if look is None else look.eevee_sample_factor()
    e.taa_render_samples = e.taa_samples = int(math.ceil(preset["eevee_taa"] * factor - 1e-9))
    e.volumetric_samples = preset["eevee_slices"]
    tile = int(preset["eevee_tile"])
    if look is not None and "pixel_exact" in look.needs():
        tile = 1 if quality == "FINAL" else min(tile, 2)
    e.volumetric_tile_size = str(tile)
    while budget and froxels(scene) > budget and tile < TILES[-1]:
        if e.volumetric_samples > LIVE_SLICES:  # slices past 128 gain little at 2 px tiles
            e.volumetric_samples = LIVE_SLICES
            continue
        tile *= 2
        e.volumetric_tile_size = str(tile)
    e.volumetric_sample_distribution = 0.8  # Blender's default; linear (0) measured no better
    e.use_volume_custom_range = False  # live: EEVEE's own range; renders: ``fitted_range``
    e.use_volumetric_shadows = False
    e.use_taa_reprojection = True


def depth_range(scene: bpy.types.Scene, obj: bpy.types.Object, margin: float = 0.02) -> tuple[float, float]:
    """Near and far distances along the scene camera's view axis of the scan's tissue box (its eight
    corners), widened by ``margin`` of the depth and kept inside the camera's clip range."""
    cam = scene.camera
    lo, hi = world_bounds(obj, "tissue_bounds")
    # a camera just placed (``frame_view``) has its world matrix only after the next depsgraph update
    m = cam.matrix_basis if cam.parent is None else cam.matrix_world
    forward = m.to_quaternion() @ Vector((0.0, 0.0, -1.0))
    origin = m.translation
    depths = [forward.dot(Vector((x, y, z)) - origin) for x in (lo.x, hi.x) for y in (lo.y, hi.y) for z in (lo.z, hi.z)]
    near, far = min(depths), max(depths)
    pad = (far - near) * margin
    return max(cam.data.clip_start, near - pad), min(cam.data.clip_end, far + pad)


def set_range(scene: bpy.types.Scene, mode: str) -> None:
    """The froxel grid's depth: "auto" (renders fit it, :func:`fitted_range`; EEVEE's own range, the
    volume objects' boxes, in the viewport) or "clip" (the camera's clip range)."""
    e = scene.eevee
    e.use_volume_custom_range = mode != "auto"
    if mode == "clip":
        e.volumetric_start, e.volumetric_end = scene.camera.data.clip_start, scene.camera.data.clip_end


def fit_range(scene: bpy.types.Scene) -> None:
    """An EEVEE scene's slices fitted to what its camera sees of the scans it renders: from the nearest
    to the farthest of their tissue boxes' :func:`depth_range` (EEVEE's own range, the volume objects'
    boxes, spends slices on the air around a scan). Nothing for Cycles, without a camera, or where the
    scene has a range of its own (``use_volume_custom_range``: ``configure`` turns it off)."""
    scans = [ob for ob in scene.objects if is_scan(ob) and not ob.hide_render]
    if (
        scene.render.engine != "BLENDER_EEVEE"
        or scene.camera is None
        or not scans
        or scene.eevee.use_volume_custom_range
    ):
        return
    ranges = [depth_range(scene, ob) for ob in scans]
    e = scene.eevee
    e.use_volume_custom_range = True
    e.volumetric_start, e.volumetric_end = min(r[0] for r in ranges), max(r[1] for r in ranges)


@contextmanager
def fitted_range(scene: bpy.types.Scene) -> Iterator[None]:
    """:func:`fit_range` for one render (the camera's), then the scene's range as it was (live work
    keeps EEVEE's own: the viewport's view is not the camera's)."""
    e = scene.eevee
    before = (e.use_volume_custom_range, e.volumetric_start, e.volumetric_end)
    fit_range(scene)
    try:
        yield
    finally:
        e.use_volume_custom_range, e.volumetric_start, e.volumetric_end = before


def froxels(scene: bpy.types.Scene, width: int = 0, height: int = 0) -> int:
    """Froxels per frame of ``scene``'s EEVEE settings at its render size (or ``width`` x ``height``):
    tiles across x tiles down x slices."""
    e, r = scene.eevee, scene.render
    tile = int(e.volumetric_tile_size)
    w, h = (
        (width, height) if width else (-(-v * r.resolution_percentage // 100) for v in (r.resolution_x, r.resolution_y))
    )
    return -(-w // tile) * -(-h // tile) * e.volumetric_samples
