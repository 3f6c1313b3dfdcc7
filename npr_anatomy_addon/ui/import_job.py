# SPDX-License-Identifier: GPL-3.0-or-later
"""The import job: the scripting API's ``prepare_scan`` on a worker thread while a modal timer shows
progress in the status bar and the progress cursor (Esc cancels). Only the last, quick step
(``add_scan``: the finished .vdb loaded into a new object) touches Blender data, on the main thread.
In background mode, and when called from a script with ``EXEC_DEFAULT``, the same work runs
synchronously.

Also the import dialog's properties (generated from the ImportSettings schema), shared by the
import and re-import operators.
"""

from __future__ import annotations

import threading
import traceback
from typing import Any

import bpy
from bpy.props import BoolProperty

from .. import api
from ..core.errors import Cancelled, NprAnatomyError, describe
from ..io.import_settings import ImportSettings
from ..look.illustration import Camera, Output
from ..look.model import Look
from ..render import live
from ..scene import camera, scan_object
from ..siblings import schema
from ..volume.normalise import Progress
from . import prefs, props

running_jobs: set = set()


class ImportJob:
    """``api.prepare_scan`` for one or more paths on a worker thread."""

    def __init__(
        self,
        paths: list,
        settings: ImportSettings,
        cache_dir: str,
        memory_limit: float = 0,
        debug: bool = False,
        labels: dict | None = None,
    ) -> None:
        self.paths = list(paths)
        self.labels = labels or {}  # prepare_scan's label keywords (one scan with its label map)
        self.settings = settings
        self.cache_dir = cache_dir
        self.memory_limit = memory_limit
        self.debug = debug
        self.progress = Progress()
        self.results = []
        self.error: BaseException | None = None
        self.responsive = False  # on a thread beside Blender's UI: the .vdb is written by a child process
        self.thread = threading.Thread(target=self._run, name="npr-anatomy-import", daemon=True)

    def _run(self):
        try:
            for path in self.paths:
                self.progress.check()
                self.results.append(
                    api.prepare_scan(
                        path,
                        self.settings,
                        cache_dir=self.cache_dir,
                        progress=self.progress,
                        memory_limit=self.memory_limit,
                        responsive=self.responsive,
                        **self.labels,
                    )
                )
        except BaseException as exc:  # reported on the main thread
            self.error = exc
            if self.debug:
                traceback.print_exc()

    def start(self) -> Any:
        running_jobs.add(self)
        self.responsive = True
        self.thread.start()
        return self

    def run_sync(self) -> Any:
        self._run()
        return self

    @property
    def done(self) -> bool:
        return not self.thread.is_alive()

    def cancel(self) -> None:
        self.progress.cancel()

    def finish(self) -> None:
        running_jobs.discard(self)


def error_text(exc: BaseException) -> str:
    return describe(exc, hint="turn on Debug in the add-on preferences for the details")


def add_scan_objects(context: bpy.types.Context, results: list, setup_scene: bool) -> list:
    """Main-thread step: objects from prepared volumes; selects the last one. Returns the objects."""
    objs = []
    try:
        for prepared in results:
            obj = api.add_scan(prepared, collection=context.collection)
            objs.append(obj)
            if hasattr(obj, props.ROOT):  # the panel's properties start from the look just built
                props.store(obj, Look(), Camera(), Output(), apply_now=False)
    except BaseException:
        scan_object.remove_datablocks([b for o in objs for b in (o.data.materials[0], o.data, o)])
        raise
    if objs:
        for ob in context.view_layer.objects:
            ob.select_set(False)
        for ob in objs:
            ob.select_set(True)
        context.view_layer.objects.active = objs[-1]
        if setup_scene:
            # the viewport is the render: the live engine at its preset (the panel's Live engine switch)
            live.configure_live(context.scene, objs[-1])
            # the framing camera becomes the scene's camera (a camera the user had stays in the scene), framed
            # on what the look shows where the panel holds it
            if getattr(getattr(objs[-1], props.ROOT, None), "initialized", False):
                props.frame(context.scene, objs[-1])
            else:
                camera.frame_camera(context.scene, objs[-1])
    return objs


# --------------------------------------------------------------------------------------------


def _import_annotations() -> dict:
    """The import dialog's properties: the ImportSettings fields (from the schema) but the DICOM
    series, which each operator offers in its own way, and the scene set-up switch."""
    ann = schema.make_props(ImportSettings, None, None)
    del ann["series_id"]
    ann["setup_scene"] = BoolProperty(
        name="Set up scene",
        default=True,
        description="Set render settings for volume NPR and add a framing camera if there is none",
    )
    return ann


class ImportSettingsProps:
    """The :class:`~.import_settings.ImportSettings` fields as operator properties (same names)."""

    __annotations__ = _import_annotations()

    def import_settings(self, series_id: str = "") -> ImportSettings:
        values = {name: kind.read(self, name) for name, kind in schema.kinds(ImportSettings) if name != "series_id"}
        return ImportSettings(**values, series_id=series_id).validate()

    def set_import_settings(self, settings: dict) -> None:
        for name, kind in schema.kinds(ImportSettings):
            if name in settings and name != "series_id":
                kind.write(self, name, settings[name], None)

    def draw_settings(self, layout: bpy.types.UILayout) -> None:
        col = layout.column()
        col.use_property_split = True
        col.prop(self, "scale")
        col.prop(self, "modality")
        col.prop(self, "intensity")
        if self.intensity != "PERCENTILE":
            sub = col.column(align=True)
            sub.prop(self, "hu_low")
            sub.prop(self, "hu_high")
        if self.intensity != "HU":
            sub = col.column(align=True)
            sub.prop(self, "percentile_low")
            sub.prop(self, "percentile_high")
            col.prop(self, "class_count")
            col.prop(self, "brain_mask")
        col.prop(self, "air_threshold")
        col.prop(self, "smoothing")
        col.prop(self, "orientation")
        col.prop(self, "keep_origin")
        col.prop(self, "filter")
        if self.filter != "NONE":
            col.prop(self, "filter_radius")
            col.prop(self, "filter_normals")
        col.prop(self, "setup_scene")


class ModalImport:
    """Shared modal machinery: ``start(context, paths, settings)`` from execute()."""

    def start(self, context: bpy.types.Context, paths: list, settings: Any, labels: dict | None = None) -> Any:
        cache_dir = prefs.cache_dir_for(context)
        job = ImportJob(paths, settings, cache_dir, prefs.memory_limit(context), prefs.debug(context), labels)
        if bpy.app.background or context.window is None:
            job.run_sync()
            return self._complete(context, job)
        self._job = job.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        self._status(context, "Importing scan...")
        return {"RUNNING_MODAL"}

    def finish_import(self, context: bpy.types.Context, results: list) -> list:
        return add_scan_objects(context, results, self.setup_scene)

    def _status(self, context, text):
        if context.workspace is not None:
            context.workspace.status_text_set(text)

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
            self._status(context, "Cancelling import...")
            return {"RUNNING_MODAL"}  # Esc is ours while importing
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if not job.done:
            context.window_manager.progress_update(int(job.progress.fraction * 100))
            self._status(
                context, f"NPR Anatomy: {job.progress.message} ({job.progress.fraction * 100:.0f}%)  -  Esc to cancel"
            )
            return {"RUNNING_MODAL"}
        self._end_modal(context)
        return self._complete(context, job)

    def _end_modal(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        self._status(context, None)

    def cancel(self, context: bpy.types.Context) -> None:  # Blender calls this if the operator is stopped from outside
        if getattr(self, "_job", None) is None:
            return
        self._job.cancel()
        self._end_modal(context)
        self._job.finish()

    def _complete(self, context, job):
        job.finish()
        if isinstance(job.error, Cancelled):
            self.report({"WARNING"}, "Import cancelled")
            return {"CANCELLED"}
        if job.error is not None:
            self.report({"ERROR"}, error_text(job.error))
            return {"CANCELLED"}
        try:
            objs = self.finish_import(context, job.results)
        except NprAnatomyError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        for prepared in job.results:
            for w in prepared.warnings:
                self.report({"WARNING"}, w)
        names = ", ".join(o.name for o in objs)
        cached = " (from cache)" if all(p.from_cache for p in job.results) else ""
        self.report({"INFO"}, f"Imported {names}{cached}")
        return {"FINISHED"}


def replace_keeping_look(obj: bpy.types.Object, prepared: Any) -> bpy.types.Object:
    """``obj`` gets the volume of a new import of its scan; its look (the panel's), place and name stay."""
    look = props.read_look(obj) if getattr(obj, props.ROOT).initialized else Look()
    return scan_object.replace_scan_data(obj, prepared, look)


class ModalReimport(ModalImport):
    """A modal import whose result replaces the volume of the object named ``self._target``."""

    _target = ""

    def finish_import(self, context: bpy.types.Context, results: list) -> list:
        obj = bpy.data.objects.get(self._target)
        if obj is None:
            raise NprAnatomyError(f"the object {self._target!r} was removed during the re-import")
        return [replace_keeping_look(obj, results[0])]
