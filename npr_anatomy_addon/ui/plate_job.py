# SPDX-License-Identifier: GPL-3.0-or-later
"""Render Plate from the panel: the scan's illustration from one to four views laid out on a page
(``outputs.plate``), one view per timer tick like Render Illustration's frames, with progress and Esc. The
plate's settings (paper, orientation, views, dpi, file) live on the scene, saved in the .blend."""

from __future__ import annotations

import os

import bpy
from bpy.props import EnumProperty, FloatProperty, PointerProperty, StringProperty

from ..core.errors import NprAnatomyError
from ..core.files import check_writable
from ..look.illustration import VIEWS
from ..outputs import plate
from . import props
from .look_ops import _ScanOperator
from .panels import _ScanPanel, active_scan
from .render_job import _back_to_live, _rendering

PROP = "npr_anatomy_plate"


class NPR_ANATOMY_PG_plate(bpy.types.PropertyGroup):
    paper: EnumProperty(
        name="Paper",
        items=[(p, p.title() if p == "LETTER" else p, f"{p} paper") for p in plate.PAPERS],
        default="A4",
        description="The plate's paper size",
    )
    orientation: EnumProperty(
        name="Orientation",
        items=[(o, o.title(), f"{o.title()} page") for o in plate.ORIENTATIONS],
        default="portrait",
        description="The page's orientation",
    )
    views: EnumProperty(
        name="Views",
        items=[(v, v.title(), f"The {v.lower()} view") for v in VIEWS],
        options={"ENUM_FLAG"},
        default={"ANTERIOR", "LEFT"},
        description="The views on the plate (one to four)",
    )
    dpi: FloatProperty(
        name="DPI",
        default=300.0,
        min=10.0,
        max=2400.0,
        soft_max=600.0,
        description="Print resolution of the views and of the plate's PNG",
    )
    path: StringProperty(
        name="Plate file",
        subtype="FILE_PATH",
        default="//plate.svg",
        description="The plate's SVG (its PNG and PDF go beside it; // = beside the .blend)",
    )


def plate_file(path: str) -> str:
    """The plate's SVG path (``//`` = beside the .blend), checked writable."""
    if path.startswith("//") and not bpy.data.filepath:
        raise NprAnatomyError(
            f"{path} is relative to the .blend file: save the .blend first, or choose an absolute plate file"
        )
    path = os.path.abspath(bpy.path.abspath(path or "//plate.svg"))
    return check_writable(path if path.lower().endswith(".svg") else path + ".svg")


class NPR_ANATOMY_OT_render_plate(_ScanOperator, bpy.types.Operator):
    """Render this scan's illustration from the chosen views and lay them out on a page: an SVG in
    millimetres (views embedded, line art and labels as vectors), a PNG at the dpi and a PDF"""

    bl_idname = "npr_anatomy.render_plate"
    bl_label = "Render Plate"
    bl_options = {"REGISTER"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj, s = active_scan(context), getattr(context.scene, PROP)
        views = [v for v in VIEWS if v in s.views]
        try:
            ill = props.read_illustration(obj)
            caption = f"{obj.name}: {', '.join(v.title() for v in views)}"
            self._job = plate.PlateJob(ill, views, plate_file(s.path), s.paper, s.orientation, s.dpi, caption)
        except (NprAnatomyError, ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._obj, _rendering[:] = obj.name, [obj.name]
        if bpy.app.background or context.window is None:
            try:
                written = plate.render_plate(context.scene, obj, self._job)
            finally:
                _back_to_live(context.scene)
            self.report({"INFO"}, f"Wrote {', '.join(written)}")
            return {"FINISHED"}
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.05, window=context.window)
        wm.progress_begin(0, self._job.total)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _end(self, context: bpy.types.Context, text: str, ok: bool) -> None:
        self._job.cancel()
        _back_to_live(context.scene)
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)
        self.report({"INFO"} if ok else {"WARNING"}, text)

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            self._end(context, f"Plate stopped after {len(job.done)} of {len(job.views)} views", False)
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        obj = bpy.data.objects.get(self._obj)
        try:
            if obj is None:
                raise NprAnatomyError("the scan object was removed: plate stopped")
            job.step(context.scene, obj)
        except (NprAnatomyError, ValueError, OSError) as exc:
            self._end(context, f"Plate failed: {exc}", False)
            return {"CANCELLED"}
        context.window_manager.progress_update(len(job.done) + job.finished)
        if context.workspace is not None:
            context.workspace.status_text_set(
                f"NPR Anatomy: plate view {len(job.done)} of {len(job.views)}  -  Esc to stop"
            )
        if not job.finished:
            return {"RUNNING_MODAL"}
        self._end(context, f"Wrote {', '.join(job.written)}", True)
        return {"FINISHED"}


class NPR_ANATOMY_PT_plate(_ScanPanel, bpy.types.Panel):
    bl_label = "Plate"
    bl_parent_id = "NPR_ANATOMY_PT_render"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: bpy.types.Context) -> None:
        s = getattr(context.scene, PROP)
        col = self.layout.column()
        col.use_property_split = True
        col.prop(s, "paper")
        col.prop(s, "orientation")
        col.prop(s, "views")
        col.prop(s, "dpi")
        col.prop(s, "path")
        if not 1 <= len(s.views) <= plate.MAX_VIEWS:
            col.label(text=f"Choose 1 to {plate.MAX_VIEWS} views", icon="ERROR")
        self.layout.operator(NPR_ANATOMY_OT_render_plate.bl_idname, icon="DOCUMENTS")


CLASSES = [NPR_ANATOMY_PG_plate, NPR_ANATOMY_OT_render_plate, NPR_ANATOMY_PT_plate]


def register_extra() -> None:
    setattr(
        bpy.types.Scene,
        PROP,
        PointerProperty(type=NPR_ANATOMY_PG_plate, name="Plate", description="The plate Render Plate lays out"),
    )


def unregister_extra() -> None:
    if hasattr(bpy.types.Scene, PROP):
        delattr(bpy.types.Scene, PROP)
