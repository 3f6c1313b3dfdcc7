# SPDX-License-Identifier: GPL-3.0-or-later
"""The style gallery: the dissertation's figures re-made on the bundled CT head, as one contact sheet.

``python -m npr_anatomy_addon gallery [--output gallery.png] [--size 320] [--engine CYCLES|EEVEE]``
``python -m npr_anatomy_addon gallery --filters [--output gallery_filters.png]``: the dissertation's
figure 25 (original, Kuwahara-, bilateral- and box-filtered skin, 3D filters at import) and the
image-space stack (edges and abstraction in the compositor) on the same head.
``--labels``: label levels, hidden labels, ghosting and cutaways on the shared abdomen CT and its
41-structure segmentation.
``--styles2``: the illustrative styles (lit spheres and a style transfer function,
boundary and silhouette enhancement, depth cueing, contours of a width in pixels) on the bundled CT
head and the shared skull-stripped MRI, each over its own kind's look.
"""

from __future__ import annotations

import os
import time
from typing import Callable

import bpy

from ..core.errors import NprAnatomyError
from ..io.import_settings import ImportSettings
from ..io.samples import SAMPLES
from ..look import brain_focus, illustration
from ..look.gallery_looks import (
    LABEL_PANELS,
    STYLES2_PANELS,
    filter_panels,
    modality_items,
    style_panels,
    styles2_items,
)
from ..look.illustration import Camera
from ..look.model import Look
from ..render import engine as render_mod
from ..scene import camera as camera_mod
from ..scene import scan_object
from ..volume import pipeline
from .contact_sheet import contact_sheet


def _render_tiles(
    items: list, size: int, engine: str, quality: str, cache_dir: str | None, tmp: str, log: Callable
) -> list:
    """[(caption, png)] for items [(caption, scan path, import settings, look, camera or None[, label
    map])], each in a fresh file."""
    tiles = []
    for i, (caption, scan, settings, look, camera, *labels) in enumerate(items):
        t = time.perf_counter()
        bpy.ops.wm.read_factory_settings(use_empty=True)
        sc = bpy.context.scene
        settings = brain_focus.import_settings(look, settings)
        prepared = pipeline.prepare_volume(scan, settings, cache_dir, labels=labels[0] if labels else "")
        look.render.engine, look.render.quality = engine, quality
        obj = scan_object.create_scan_object(prepared, sc.collection, look=look)
        ill = illustration.Illustration(scan, settings, look, camera or illustration.Camera())
        ill.output.size = [size, size]
        path = os.path.join(tmp, f"{i:02d}.png")
        render_mod.render_illustration(sc, obj, ill, path)
        tiles.append((caption, path))
        log(f"[{i + 1}/{len(items)}] {caption}: {time.perf_counter() - t:.1f} s")
    return tiles


def _tile_dir(output: str) -> str:
    tmp = os.path.join(os.path.dirname(os.path.abspath(output)), ".gallery-tiles")
    os.makedirs(tmp, exist_ok=True)
    return tmp


def render_filter_gallery(
    output: str,
    size: int = 320,
    engine: str = "CYCLES",
    quality: str = "FINAL",
    sample: str = "CT_HEAD",
    cache_dir: str | None = None,
    columns: int = 4,
    log: Callable = print,
) -> str:
    s = SAMPLES[sample]
    items = [
        (caption, s.path, ImportSettings(modality=s.modality, **imp), look, None)
        for caption, imp, look in filter_panels()
    ]
    tmp = _tile_dir(output)
    return _contact_sheet(_render_tiles(items, size, engine, quality, cache_dir, tmp, log), output, size, columns, tmp)


def render_modality_gallery(
    output: str,
    size: int = 320,
    engine: str = "CYCLES",
    quality: str = "FINAL",
    shared_data: str = "",
    cache_dir: str | None = None,
    columns: int = 4,
    log: Callable = print,
) -> str:
    """One panel per look made for a kind of scan, on a real scan of that kind."""
    items = modality_items(shared_data)
    if not items:
        raise NprAnatomyError(f"{shared_data}: none of the scans of the modality gallery is there")
    tmp = _tile_dir(output)
    return _contact_sheet(_render_tiles(items, size, engine, quality, cache_dir, tmp, log), output, size, columns, tmp)


def render_styles2_gallery(
    output: str,
    size: int = 320,
    engine: str = "CYCLES",
    quality: str = "FINAL",
    shared_data: str = "",
    cache_dir: str | None = None,
    log: Callable = print,
) -> str:
    """Lit spheres, enhancement, depth cueing and contours in pixels on the CT head and an MRI, one row of
    panels per scan."""
    items = styles2_items(shared_data)
    tmp = _tile_dir(output)
    return _contact_sheet(
        _render_tiles(items, size, engine, quality, cache_dir, tmp, log), output, size, len(STYLES2_PANELS) // 2, tmp
    )


def render_label_gallery(
    output: str,
    size: int = 320,
    engine: str = "CYCLES",
    quality: str = "FINAL",
    shared_data: str = "",
    cache_dir: str | None = None,
    columns: int = 3,
    log: Callable = print,
) -> str:
    """Label levels, hidden labels, ghosting and a cutaway on the shared abdomen CT and its segmentation."""
    scan = os.path.join(shared_data, "ct_abdomen", "example_ct.nii.gz")
    if not os.path.exists(scan):
        raise NprAnatomyError(f"{shared_data}: the abdomen CT of the label gallery is not there (ct_abdomen/)")
    tmp = _tile_dir(output)
    seg = os.path.join(shared_data, "ct_abdomen", "example_seg.nii.gz")  # its names file lies beside it
    items = [
        (caption, scan, ImportSettings(), Look.from_dict(look), Camera.from_dict(cam), seg)
        for caption, look, cam in LABEL_PANELS
    ]
    tiles = _render_tiles(items, size, engine, quality, cache_dir, tmp, log)
    return _contact_sheet(tiles, output, size, columns, tmp)


def render_gallery(
    output: str,
    size: int = 320,
    engine: str = "CYCLES",
    quality: str = "FINAL",
    sample: str = "CT_HEAD",
    cache_dir: str | None = None,
    columns: int = 4,
    log: Callable = print,
) -> str:
    s = SAMPLES[sample]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    prepared = pipeline.prepare_volume(s.path, ImportSettings(modality=s.modality), cache_dir)
    obj = scan_object.create_scan_object(prepared, sc.collection)
    sc.render.resolution_x = sc.render.resolution_y = size
    camera_mod.frame_camera(sc, obj, "ANTERIOR")
    tiles = []
    tmp = os.path.join(os.path.dirname(os.path.abspath(output)), ".gallery-tiles")
    os.makedirs(tmp, exist_ok=True)
    items = style_panels()
    for i, (caption, look) in enumerate(items):
        t = time.perf_counter()
        scan_object.apply_look(obj, look)
        render_mod.configure_render(sc, obj, quality, engine, look)
        path = os.path.join(tmp, f"{i:02d}.png")
        render_mod.render_to_file(sc, path, scale=render_mod.render_scale(quality, look, engine))
        tiles.append((caption, path))
        log(f"[{i + 1}/{len(items)}] {caption}: {time.perf_counter() - t:.1f} s")
    return _contact_sheet(tiles, output, size, columns, tmp)


def _contact_sheet(tiles, output, size, columns, tmp):
    """The sheet of ``tiles`` [(caption, png)] at ``output``; the tiles and their folder are removed."""
    contact_sheet(tiles, output, size, columns)
    for _, path in tiles:
        os.remove(path)
    os.rmdir(tmp)
    return output
