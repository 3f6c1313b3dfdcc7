# SPDX-License-Identifier: GPL-3.0-or-later
"""Everything an illustration's output settings ask for: the PNG, its EXR layers and line-art SVG,
turntable frames and their animated preview, with the scan alone in the images."""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Callable

import bpy
from PIL import Image

from ..render import engine as render_mod
from . import line_art
from .exr_layers import render_exr


def turntable_frames(ill: Any) -> list:
    """The illustrations of a turntable: ``ill.output.turntable`` azimuths, a full turn from the
    config's camera."""
    n = ill.output.turntable
    out = []
    for k in range(n):
        az = (ill.camera.azimuth + 360.0 * k / n) % 360.0
        az = az - 360.0 if az > 180.0 else az
        out.append(dataclasses.replace(ill, camera=dataclasses.replace(ill.camera, azimuth=round(az, 6))))
    return out


def output_plan(ill: Any, png_path: str) -> list:
    """``[(illustration, png_path, exr_path or None)]``: one entry per image an illustration makes.

    A still writes ``png_path`` (and ``.exr`` beside it); a turntable writes ``<stem>_0001.png``...
    in the PNG's folder."""
    stem, _ = os.path.splitext(png_path)
    frames = turntable_frames(ill) if ill.output.turntable else [ill]
    plan = []
    for k, frame in enumerate(frames, 1):
        png = f"{stem}_{k:04d}.png" if ill.output.turntable else png_path
        plan.append((frame, png, os.path.splitext(png)[0] + ".exr" if ill.output.exr else None))
    return plan


def svg_path(png_path: str) -> str:
    return os.path.splitext(png_path)[0] + ".svg"


def preview_path(png_path: str) -> str:
    return os.path.splitext(png_path)[0] + "_turntable.gif"


def render_one(
    scene: bpy.types.Scene, obj: bpy.types.Object, ill: Any, png: str, exr: str | None = None, reuse: bool = False
) -> list:
    render_mod.render_illustration(scene, obj, ill, png, reuse=reuse)
    if exr:
        # without an image-space stack the PNG's render is the beauty layer: not rendered twice (unless
        # it was rendered at a share of the size: PREVIEW, ``render_mod.render_scale``)
        look = ill.look
        full = render_mod.render_scale(look.render.quality, look, look.render.engine) == 1.0
        render_exr(scene, obj, ill, exr, beauty_rendered=full and not look.post.enabled)
    svg = None
    if ill.output.svg or ill.output.labels.enabled:
        svg = line_art.export_svg(scene, obj, ill, svg_path(png) if ill.output.svg else None, png)
        if ill.output.labels.enabled:  # the PNG was redrawn with its labels: its config note again
            render_mod.finish_png(png, render_mod.illustration_note(ill))
    return [p for p in (png, exr, svg) if p]


def write_preview(frames: list, path: str, background: Any = None, fps: float = 12.0) -> str:
    """An animated GIF of the turntable PNGs, over the background (white when transparent)."""
    bg = tuple(int(round(c * 255)) for c in background) if background not in (None, "TRANSPARENT") else (255,) * 3
    images = []
    for f in frames:
        im = Image.open(f).convert("RGBA")
        base = Image.new("RGBA", im.size, (*bg, 255))
        images.append(Image.alpha_composite(base, im).convert("RGB").quantize(colors=255))
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0)
    return path


def render_outputs(
    scene: bpy.types.Scene,
    obj: bpy.types.Object,
    ill: Any,
    png_path: str,
    progress: Callable | None = None,
    reuse: bool = False,
) -> list:
    """Everything ``ill.output`` asks for, with ``obj`` alone in the images (other objects of the
    scene are hidden while rendering); returns the files written. ``progress(done, total, path)``.

    A turntable's frames after the first only move the camera, with Cycles' persistent data on: the
    look is applied and the scene set up once. ``reuse``: the scene is already set up for ``ill``
    but for its camera (a batch's previous job), so the first frame reuses it too."""
    plan = output_plan(ill, png_path)
    written = []
    with render_mod.alone(scene, obj), render_mod.persistent_data(scene, len(plan) > 1):
        for k, (frame, png, exr) in enumerate(plan, 1):
            written += render_one(scene, obj, frame, png, exr, reuse=reuse or k > 1)
            if progress:
                progress(k, len(plan), png)
    if ill.output.turntable and ill.output.preview:
        written.append(write_preview([p for _, p, _ in plan], preview_path(png_path), ill.output.background))
    return written
