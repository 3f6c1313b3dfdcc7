# SPDX-License-Identifier: GPL-3.0-or-later
"""The style gallery: the dissertation's figures re-made on the bundled CT head, as one contact sheet.

``python -m npr_anatomy_addon gallery [--output gallery.png] [--size 320] [--engine CYCLES|EEVEE]``
``python -m npr_anatomy_addon gallery --filters [--output gallery_filters.png]``: the dissertation's
figure 25 (original, Kuwahara-, bilateral- and box-filtered skin, 3D filters at import) and the
image-space stack (edges and abstraction in the compositor) on the same head.
"""

from __future__ import annotations

import os
import time
from typing import Callable

from .look import Look


def _look(bone="NONE", contours=False, skin=None, **kw) -> Look:
    look = Look()
    lv = look.levels[0]
    lv.shading = bone
    lv.contours.enabled = contours
    if skin is not None:
        look.levels[1].shading = skin
    for key, value in kw.items():
        obj, attr = key.split("__")
        target = {"tf": look.transfer_function.skin, "bone": lv, "toon": lv.toon, "skin": look.levels[1],
                  "skinx": look.levels[1].xtoon}[obj]
        setattr(target, attr, value)
    return look.validate()


def panels() -> list[tuple[str, Look]]:
    """(caption, look) for each panel, in the order of the dissertation's figures (its numbering:
    contours 11, Phong 12, toon 13, two-tone 14, hatching 15, X-Toon 16, toon thresholds 19, X-Toon
    skin opacities 20, Phong bone + X-Toon skin 23, Phong focus + desaturated context 24)."""
    toon = []
    for th, tones in (([0.5], [0.45, 1.0]), ([0.35, 0.7], [0.4, 0.75, 1.0]),
                      ([0.15, 0.35, 0.6, 0.85], [0.3, 0.55, 0.75, 0.9, 1.0])):
        toon.append((f"Toon, {len(th)} threshold{'s' if len(th) > 1 else ''} (fig. {13 if len(th) == 4 else 19})",
                     _look("TOON", True, toon__thresholds=th, toon__tones=tones)))
    return [
        ("Contours (fig. 11)", _look("NONE", True)),
        ("Phong (fig. 12)", _look("PHONG", False)),
        *toon,
        ("Two-tone (fig. 14)", _look("TWO_TONE", True)),
        ("Hatching (fig. 15)", _look("HATCHING", True)),
        ("X-Toon (fig. 16)", _look("XTOON", True)),
        ("Phong bone, X-Toon skin 0.02 (fig. 20, 23)", _look("PHONG", True, skin="XTOON", tf__opacity=0.02)),
        ("X-Toon skin, opacity 0.08 (fig. 20)", _look("PHONG", True, skin="XTOON", tf__opacity=0.08)),
        ("X-Toon skin, opacity 0.25 (fig. 20)", _look("PHONG", True, skin="XTOON", tf__opacity=0.25)),
        ("Focus + desaturated context (fig. 24)", Look().validate()),
    ]


def _filter_look(filtered: bool) -> Look:
    look = Look()
    skin = look.levels[1]
    skin.shading, skin.filtered = "PHONG", filtered
    skin.abstraction.saturation = False
    look.transfer_function.skin.opacity = 0.12
    return look.validate()


def filter_panels() -> list[tuple[str, dict, Look]]:
    """(caption, import settings overrides, look): figure 25, then image-space effects."""
    def post(**parts):
        look = _filter_look(False)
        for part, values in parts.items():
            for k, v in values.items():
                setattr(getattr(look.post, part), k, v)
        return look.validate()

    return [
        ("Original (fig. 25a)", {}, _filter_look(False)),
        ("3D Kuwahara r=2 skin (fig. 25b)", {"filter": "KUWAHARA", "filter_radius": 2.0}, _filter_look(True)),
        ("3D bilateral s=1.5 skin (fig. 25c)", {"filter": "BILATERAL", "filter_radius": 1.5}, _filter_look(True)),
        ("3D box r=2 skin (fig. 25d)", {"filter": "BOX", "filter_radius": 2.0}, _filter_look(True)),
        ("2D Sobel outline of the bone", {}, post(edges={"method": "SOBEL", "source": "FOCUS_MASK",
                                                         "threshold": 0.2, "color": (0.1, 0.05, 0.02)})),
        ("2D DoG lines on depth", {}, post(edges={"method": "DOG", "source": "DEPTH", "width": 1.2,
                                                  "threshold": 0.1})),
        ("2D Kuwahara on the skin", {}, post(abstraction={"method": "KUWAHARA", "where": "CONTEXT", "size": 6})),
        ("2D anisotropic Kuwahara + outline", {}, post(
            abstraction={"method": "ANISOTROPIC_KUWAHARA", "where": "ALL", "size": 6},
            edges={"method": "SOBEL", "source": "FOCUS_MASK", "threshold": 0.2})),
    ]


def render_filter_gallery(output: str, size: int = 320, engine: str = "CYCLES", quality: str = "FINAL",
                          sample: str = "CT_HEAD", cache_dir: str | None = None, columns: int = 4,
                          log: Callable = print) -> str:
    import bpy

    from . import illustration, pipeline, scan_object
    from . import render as render_mod
    from .import_settings import ImportSettings
    from .samples import SAMPLES

    s = SAMPLES[sample]
    tmp = os.path.join(os.path.dirname(os.path.abspath(output)), ".gallery-tiles")
    os.makedirs(tmp, exist_ok=True)
    tiles = []
    items = filter_panels()
    for i, (caption, imp, look) in enumerate(items):
        t = time.perf_counter()
        bpy.ops.wm.read_factory_settings(use_empty=True)
        sc = bpy.context.scene
        settings = ImportSettings(**imp)
        prepared = pipeline.prepare_volume(s.path, settings, cache_dir)
        obj = scan_object.create_scan_object(prepared, sc.collection, look=look)
        look.render.engine, look.render.quality = engine, quality
        ill = illustration.Illustration(s.path, settings, look)
        ill.output.size = [size, size]
        path = os.path.join(tmp, f"{i:02d}.png")
        render_mod.render_illustration(sc, obj, ill, path)
        tiles.append((caption, path))
        log(f"[{i + 1}/{len(items)}] {caption}: {time.perf_counter() - t:.1f} s")
    return _contact_sheet(tiles, output, size, columns, tmp)


def render_gallery(output: str, size: int = 320, engine: str = "CYCLES", quality: str = "FINAL",
                   sample: str = "CT_HEAD", cache_dir: str | None = None, columns: int = 4,
                   log: Callable = print) -> str:
    import bpy

    from . import camera as camera_mod
    from . import pipeline, scan_object
    from . import render as render_mod
    from .import_settings import ImportSettings
    from .samples import SAMPLES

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
    items = panels()
    for i, (caption, look) in enumerate(items):
        t = time.perf_counter()
        scan_object.apply_look(obj, look)
        render_mod.configure_render(sc, obj, quality, engine, look)
        path = os.path.join(tmp, f"{i:02d}.png")
        render_mod.render_to_file(sc, path)
        tiles.append((caption, path))
        log(f"[{i + 1}/{len(items)}] {caption}: {time.perf_counter() - t:.1f} s")
    return _contact_sheet(tiles, output, size, columns, tmp)


def _contact_sheet(tiles, output, size, columns, tmp):
    """The sheet of ``tiles`` [(caption, png)] at ``output``; the tiles and their folder are removed."""
    from PIL import Image, ImageDraw

    rows = (len(tiles) + columns - 1) // columns
    label = 22
    sheet = Image.new("RGB", (columns * size, rows * (size + label)), (38, 40, 46))
    draw = ImageDraw.Draw(sheet)
    for i, (caption, path) in enumerate(tiles):
        x, y = (i % columns) * size, (i // columns) * (size + label)
        tile = Image.open(path).convert("RGBA")
        bg = Image.new("RGBA", tile.size, (38, 40, 46, 255))
        sheet.paste(Image.alpha_composite(bg, tile).convert("RGB"), (x, y))
        draw.text((x + 6, y + size + 4), caption, fill=(225, 225, 225))
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    sheet.save(output, optimize=True)
    for _, path in tiles:
        os.remove(path)
    os.rmdir(tmp)
    return output
