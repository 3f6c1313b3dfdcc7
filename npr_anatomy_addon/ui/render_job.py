# SPDX-License-Identifier: GPL-3.0-or-later
"""Render Illustration from the panel: one still through Blender's own render job (render window,
progress, Esc), or several images (turntable frames, EXR layers) one per timer tick, like the import
job, so the UI answers between them."""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import bpy

from ..core.errors import NprAnatomyError
from ..core.files import check_writable
from ..outputs import marks
from ..outputs import render_outputs as outputs
from ..render import eevee
from ..render import engine as render
from ..scene.scan_object import apply_look
from . import props
from .live_engine import apply_live
from .look_ops import _ScanOperator
from .panels import active_scan

_pending_renders: list = []
_hidden: list = []  # objects hidden from the render in progress (the scan renders alone)
_rendering: list = []  # the scan whose illustration renders: the live settings come back after it


def _back_to_live(scene) -> None:
    """The scene's live settings again, after rendering with the look's own engine and quality."""
    while _rendering:
        try:
            apply_live(scene, bpy.data.objects.get(_rendering.pop()))
        except NprAnatomyError as exc:  # the look the render refused: the scene stays as it rendered
            print(f"NPR Anatomy: live settings not restored: {exc}")


def _render_done(scene, *args):
    while _pending_renders:
        path, note, planned = _pending_renders.pop()
        img = bpy.data.images.get("Render Result")
        if img is None:
            continue
        img.save_render(path, scene=scene)
        marks.draw(path, planned)
        render.finish_png(path, note)
        print(f"NPR Anatomy: wrote {path}")
    _remove_render_handlers()
    _show_hidden()
    _back_to_live(scene)


def _render_cancelled(scene, *args):
    _pending_renders.clear()
    _remove_render_handlers()
    _show_hidden()
    _back_to_live(scene)


def _show_hidden():
    render.show_hidden(_hidden)
    _hidden.clear()


def _remove_render_handlers():
    for lst, fn in (
        (bpy.app.handlers.render_complete, _render_done),
        (bpy.app.handlers.render_cancel, _render_cancelled),
    ):
        if fn in lst:
            lst.remove(fn)


def output_file(obj: bpy.types.Object, path: str) -> str:
    """The PNG a 'Render Illustration' writes: ``path`` (``//`` = beside the .blend), default name."""
    path = path or f"//{bpy.path.clean_name(obj.name)}.png"
    if path.startswith("//") and not bpy.data.filepath:
        raise NprAnatomyError(
            f"{path} is relative to the .blend file: save the .blend first, or choose an absolute output path"
        )
    path = os.path.abspath(bpy.path.abspath(path))
    if not path.lower().endswith(".png"):
        path += ".png"
    return check_writable(path)


class FrameJob:
    """The images of an illustration, rendered one per ``step()``."""

    def __init__(self, obj: bpy.types.Object, ill: Any, path: str) -> None:
        self.obj_name, self.ill, self.path = obj.name, ill, path
        self.plan, self.done, self.written = outputs.output_plan(ill, path), 0, []

    @property
    def finished(self) -> bool:
        return self.done == len(self.plan)

    def step(self, scene: bpy.types.Scene) -> None:
        obj = bpy.data.objects.get(self.obj_name)
        if obj is None:
            raise NprAnatomyError("the scan object was removed: render stopped")
        frame, png, exr = self.plan[self.done]
        self.written += outputs.render_one(scene, obj, frame, png, exr)
        self.done += 1
        if self.finished and self.ill.output.turntable and self.ill.output.preview:
            self.written.append(
                outputs.write_preview(
                    [p for _, p, _ in self.plan], outputs.preview_path(self.path), self.ill.output.background
                )
            )


class _Render(_ScanOperator):
    """What Render Illustration and Export Line Art share (a mixin: Blender registers only the operators)."""

    bl_options = {"REGISTER"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        try:
            path = output_file(obj, obj.npr_anatomy.output_path)
            ill = self.illustration(obj)
            _rendering[:] = [obj.name]
            if bpy.app.background or context.window is None:
                try:
                    written = outputs.render_outputs(context.scene, obj, ill, path)
                finally:
                    _back_to_live(context.scene)
                self.report({"INFO"}, f"Wrote {', '.join(written)}")
                return {"FINISHED"}
            apply_look(obj, ill.look, validated=True)
            render.setup_illustration(context.scene, obj, ill)
        except (NprAnatomyError, ValueError, OSError) as exc:
            _back_to_live(context.scene)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        if ill.output.exr or ill.output.svg or ill.output.turntable:
            return self._start_frames(context, FrameJob(obj, ill, path))
        # one still: Blender's own render job, saved when complete
        render.png_settings(context.scene)
        _pending_renders[:] = [(path, render.illustration_note(ill), marks.plan(context.scene, obj, ill.output))]
        bpy.app.handlers.render_complete.append(_render_done)
        bpy.app.handlers.render_cancel.append(_render_cancelled)
        _hidden[:] = render.isolate(context.scene, obj)  # shown again when the render ends
        eevee.fit_range(context.scene)  # for this camera; the live settings come back after
        bpy.ops.render.render("INVOKE_DEFAULT")
        self.report({"INFO"}, f"Rendering to {path}")
        return {"FINISHED"}

    def _start_frames(self, context, job):
        self._job = job
        _hidden[:] = render.isolate(context.scene, active_scan(context))
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.05, window=context.window)
        wm.progress_begin(0, len(job.plan))
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _end(self, context, text):
        _show_hidden()
        _back_to_live(context.scene)
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)
        self.report({"INFO"} if text.startswith("Wrote") else {"WARNING"}, text)

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            self._end(context, f"Render stopped after {job.done} of {len(job.plan)} images")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            job.step(context.scene)
        except (NprAnatomyError, ValueError, OSError) as exc:
            self._end(context, f"Render failed: {exc}")
            return {"CANCELLED"}
        context.window_manager.progress_update(job.done)
        if context.workspace is not None:
            context.workspace.status_text_set(
                f"NPR Anatomy: rendered {job.done} of {len(job.plan)} images  -  Esc to stop"
            )
        if not job.finished:
            return {"RUNNING_MODAL"}
        self._end(context, f"Wrote {len(job.written)} files: {job.written[0]} ...")
        return {"FINISHED"}

    def illustration(self, obj: bpy.types.Object) -> Any:
        return props.read_illustration(obj)


class NPR_ANATOMY_OT_render_illustration(_Render, bpy.types.Operator):
    """Render this scan's illustration (look, camera, size, background) to the output PNG, with the
    multilayer EXR, line art and turntable frames when the Render settings ask for them"""

    bl_idname = "npr_anatomy.render_illustration"
    bl_label = "Render Illustration"


class NPR_ANATOMY_OT_export_line_art(_Render, bpy.types.Operator):
    """Render this scan's illustration and its line art: a layered SVG beside the output PNG (one layer
    per level: its visible regions and its contour lines as strokes), for Inkscape or Illustrator"""

    bl_idname = "npr_anatomy.export_line_art"
    bl_label = "Export Line Art"

    def illustration(self, obj: bpy.types.Object) -> Any:
        ill = props.read_illustration(obj)
        return dataclasses.replace(ill, output=dataclasses.replace(ill.output, svg=True))


CLASSES = [NPR_ANATOMY_OT_render_illustration, NPR_ANATOMY_OT_export_line_art]


def unregister_extra() -> None:
    _remove_render_handlers()
    _pending_renders.clear()
    _show_hidden()
