# SPDX-License-Identifier: GPL-3.0-or-later
"""EEVEE's volume settings: the froxel grid a quality asks for, its size (what a GPU frame costs) and
its depth range.

EEVEE evaluates a volume's shader once per froxel -- a cell ``volumetric_tile_size`` pixels square and
one of ``volumetric_samples`` slices deep -- and jitters the cells between its render (TAA) samples.
Measured against Cycles (``bench/bench_eevee.py``): the slices matter most (with too few, a froxel's one
shading point lies deep inside the bone, where the gradient's normals are noise: a dark, grainy picture),
then the tile (a blur of its width), then 8-16 render samples; the depth range needs nothing, because
EEVEE already clips its slices to the volume objects' boxes (a custom range fitted to the tissue box, or
the camera's clip range, gave the same picture), and volume shadows and lights add nothing to an
emission-absorption look. A quality names its grid as froxels across the image's longer side, so the
viewport's froxels cover the same share of the anatomy at any window size.
"""

from __future__ import annotations

import math
from typing import Any

import bpy
from mathutils import Vector

from .camera import world_bounds

TILES = (1, 2, 4, 8, 16)          # the tile sizes EEVEE offers (pixels)


def tile_for(width: int, height: int, across: int) -> int:
    """The tile (pixels) that gives about ``across`` froxels over the longer of ``width`` and ``height``:
    the power of two nearest ``longer / across`` (in octaves), within EEVEE's tiles."""
    ratio = max(width, height) / max(1, across)
    return min(TILES, key=lambda t: abs(math.log2(t) - math.log2(max(ratio, 1e-6))))


def configure(scene: bpy.types.Scene, preset: dict, look: Any = None, quality: str = "FINAL") -> None:
    """EEVEE's settings of a quality ``preset`` (a row of ``render.QUALITY``) at the scene's resolution,
    for render and viewport alike (the viewport's samples are the render's: the viewport is the render).
    Styles drawn in screen pixels (``needs`` "pixel_exact": hatching) get 1 px froxels at FINAL and 2 px
    below: their strokes are a pattern in pixels, which a froxel flattens to one value."""
    e, r = scene.eevee, scene.render
    e.taa_render_samples = e.taa_samples = preset["eevee_taa"]
    e.volumetric_samples = preset["eevee_slices"]
    tile = tile_for(r.resolution_x, r.resolution_y, preset["eevee_across"])
    if look is not None and "pixel_exact" in look.needs():
        tile = 1 if quality == "FINAL" else min(tile, 2)
    e.volumetric_tile_size = str(tile)
    e.volumetric_sample_distribution = 0.8      # Blender's default; linear (0) measured no better
    e.use_volume_custom_range = False           # EEVEE fits the slices to the volume objects' boxes
    e.use_volumetric_shadows = False
    e.use_taa_reprojection = True


def depth_range(scene: bpy.types.Scene, obj: bpy.types.Object, margin: float = 0.02) -> tuple[float, float]:
    """Near and far distances along the scene camera's view axis of the scan's tissue box (its eight
    corners), widened by ``margin`` of the depth and kept inside the camera's clip range."""
    cam = scene.camera
    lo, hi = world_bounds(obj, "tissue_bounds")
    forward = cam.matrix_world.to_quaternion() @ Vector((0.0, 0.0, -1.0))
    origin = cam.matrix_world.translation
    depths = [forward.dot(Vector((x, y, z)) - origin) for x in (lo.x, hi.x) for y in (lo.y, hi.y)
              for z in (lo.z, hi.z)]
    near, far = min(depths), max(depths)
    pad = (far - near) * margin
    return max(cam.data.clip_start, near - pad), min(cam.data.clip_end, far + pad)


def set_range(scene: bpy.types.Scene, obj: bpy.types.Object, mode: str) -> None:
    """The froxel grid's depth: "auto" (EEVEE fits the volume objects' boxes), "fit" (the scan's tissue
    box as the camera sees it, :func:`depth_range`) or "clip" (the camera's clip range)."""
    e = scene.eevee
    e.use_volume_custom_range = mode != "auto"
    if mode == "fit":
        e.volumetric_start, e.volumetric_end = depth_range(scene, obj)
    elif mode == "clip":
        e.volumetric_start, e.volumetric_end = scene.camera.data.clip_start, scene.camera.data.clip_end


def froxels(scene: bpy.types.Scene, width: int = 0, height: int = 0) -> int:
    """Froxels per frame of ``scene``'s EEVEE settings at its render size (or ``width`` x ``height``):
    tiles across x tiles down x slices."""
    e, r = scene.eevee, scene.render
    tile = int(e.volumetric_tile_size)
    w, h = (width, height) if width else (-(-v * r.resolution_percentage // 100)
                                          for v in (r.resolution_x, r.resolution_y))
    return -(-w // tile) * -(-h // tile) * e.volumetric_samples
