# SPDX-License-Identifier: GPL-3.0-or-later
"""Scan objects whose grid file is gone: a .blend moved without its cache folder, or a cache deleted
under a saved .blend. Without a check they open as empty volumes and render empty images.

On load every scan object's grid file is checked. A missing one is reported on the console and in
the panel (with a Re-import button: ``npr_anatomy.restore_grids``, the scan's own settings); in
background mode (scripts, batch renders), where nobody can press it, the scan is re-imported from its
original file right away when that file is still there. Rendering a scan whose grids are missing is
refused with the same words (``scan_object.check_grid``), and an F12 render says so on the console.
"""

from __future__ import annotations

import os
import sys

import bpy
from bpy.app.handlers import persistent

from ..core.errors import NprAnatomyError, describe
from ..io.import_settings import ImportSettings
from ..scene import scan_object
from ..volume.pipeline import prepare_volume
from . import prefs
from .import_job import ModalReimport, replace_keeping_look


def missing(objects: object = None) -> list:
    """Scan objects (of ``objects``, default every object) whose grid file is missing."""
    return [
        o
        for o in (bpy.data.objects if objects is None else objects)
        if scan_object.is_scan(o) and scan_object.missing_grid(o)
    ]


def reimport_missing(obj: bpy.types.Object, cache_dir: str | None = None) -> bpy.types.Object:
    """Re-import ``obj``'s scan from its original file with its own import settings, keeping its look,
    place and name (synchronously: scripts and background mode)."""
    info = scan_object.scan_info(obj)
    settings = ImportSettings.from_dict(info.settings)
    prepared = prepare_volume(
        info.source,
        settings,
        cache_dir or prefs.cache_dir_for(),
        memory_limit=prefs.memory_limit(),
        **info.label_sources,
    )
    return replace_keeping_look(obj, prepared)


@persistent
def _on_load(_filepath: str = "", *_args: object) -> None:
    for obj in missing():
        text = scan_object.missing_grid_text(obj)
        source = scan_object.scan_info(obj).source
        if bpy.app.background and "re-import it" in text:
            print(f"npr_anatomy: warning: {text}; re-importing it now", file=sys.stderr, flush=True)
            try:
                reimport_missing(obj)
            except NprAnatomyError as exc:
                print(f"npr_anatomy: error: re-import of {source} failed: {describe(exc)}", file=sys.stderr)
        else:
            print(f"npr_anatomy: warning: {text}", file=sys.stderr, flush=True)


@persistent
def _on_render(scene: bpy.types.Scene, *_args: object) -> None:
    for obj in missing(scene.objects):
        if not obj.hide_render:
            print(
                f"npr_anatomy: error: {scan_object.missing_grid_text(obj)}: it renders as empty space",
                file=sys.stderr,
                flush=True,
            )


class NPR_ANATOMY_OT_restore_grids(ModalReimport, bpy.types.Operator):
    """Import the active scan again from its original file, with its own import settings, because its grid
    file is missing (the .blend was moved without its cache, or the cache was deleted); the look stays"""

    bl_idname = "npr_anatomy.restore_grids"
    bl_label = "Re-import Missing Grids"
    bl_options = {"REGISTER", "UNDO"}

    setup_scene = False

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        obj = context.active_object
        return scan_object.is_scan(obj) and bool(scan_object.missing_grid(obj))

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = context.active_object
        info = scan_object.scan_info(obj)
        if not os.path.exists(info.source):
            self.report({"ERROR"}, scan_object.missing_grid_text(obj))
            return {"CANCELLED"}
        self._target = obj.name
        return self.start(context, [info.source], ImportSettings.from_dict(info.settings), info.label_sources)


CLASSES: list = [NPR_ANATOMY_OT_restore_grids]


def register_extra() -> None:
    bpy.app.handlers.load_post.append(_on_load)
    bpy.app.handlers.render_pre.append(_on_render)


def unregister_extra() -> None:
    for lst, fn in ((bpy.app.handlers.load_post, _on_load), (bpy.app.handlers.render_pre, _on_render)):
        if fn in lst:
            lst.remove(fn)
