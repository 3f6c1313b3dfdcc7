# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators, menu entries and the drag-and-drop file handler: thin layers over plain functions.

Import runs ``pipeline.prepare_volume`` on a worker thread while a modal timer shows progress in the
status bar and the progress cursor; Esc cancels. Only the last, quick step (loading the finished .vdb
into a new object) touches Blender data, on the main thread. In background mode, and when called
from a script with ``EXEC_DEFAULT``, the same work runs synchronously.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import traceback

import bpy
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import prefs, samples, scene as scene_mod
from .errors import Cancelled, NprAnatomyError
from .config import Camera, Output
from .look import ImportSettings, Look
from .pipeline import prepare_volume
from .scan_io import FILE_FILTER, SCAN_EXTENSIONS, has_scan_extension, list_dicom_series
from .volume import Progress

_ORIENTATIONS = [("FILE", "From file", "Use the direction stored in the file")] + [
    (c, c, f"Index axes x, y, z point to the patient's {c[0]}, {c[1]}, {c[2]} (L/R, P/A, S/I)")
    for c in ("LPS", "LPI", "RPS", "RPI", "LAS", "LAI", "RAS", "RAI")
]

_running_jobs: set = set()


class ImportJob:
    """``prepare_volume`` for one or more paths on a worker thread."""

    def __init__(self, paths, settings: ImportSettings, cache_dir: str):
        self.paths = list(paths)
        self.settings = settings
        self.cache_dir = cache_dir
        self.progress = Progress()
        self.results = []
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, name="npr-anatomy-import", daemon=True)

    def _run(self):
        try:
            for path in self.paths:
                self.progress.check()
                self.results.append(prepare_volume(path, self.settings, self.cache_dir, self.progress))
        except BaseException as exc:  # reported on the main thread
            self.error = exc
            if not isinstance(exc, (NprAnatomyError, MemoryError)):
                traceback.print_exc()

    def start(self):
        _running_jobs.add(self)
        self.thread.start()
        return self

    def run_sync(self):
        self._run()
        return self

    @property
    def done(self) -> bool:
        return not self.thread.is_alive()

    def cancel(self):
        self.progress.cancel()

    def finish(self):
        _running_jobs.discard(self)


def error_text(exc: BaseException) -> str:
    if isinstance(exc, NprAnatomyError):
        return str(exc)
    if isinstance(exc, MemoryError):
        return "out of memory while importing the scan"
    return f"unexpected error: {exc.__class__.__name__}: {exc} (details in the system console)"


def add_scan_objects(context, results, setup_scene: bool):
    """Main-thread step: objects from prepared volumes; selects the last one. Returns the objects."""
    from . import props

    objs = []
    try:
        for prepared in results:
            obj = scene_mod.create_scan_object(prepared, context.collection)
            objs.append(obj)
            if hasattr(obj, props.ROOT):   # the panel's properties start from the look just built
                props.store(obj, Look(), Camera(), Output(), apply_now=False)
    except BaseException:
        scene_mod.remove_datablocks([b for o in objs for b in (o.data.materials[0], o.data, o)])
        raise
    if objs:
        for ob in context.view_layer.objects:
            ob.select_set(False)
        for ob in objs:
            ob.select_set(True)
        context.view_layer.objects.active = objs[-1]
        if setup_scene:
            scene_mod.configure_render(context.scene, objs[-1], "FINAL")
            if context.scene.camera is None:
                scene_mod.frame_camera(context.scene, objs[-1])
    return objs


# --------------------------------------------------------------------------------------------


_DEFAULTS = ImportSettings()
_FIELDS = {f.name: f for f in dataclasses.fields(ImportSettings)}


def _schema(name: str) -> dict:
    """Default and range of an ImportSettings field, for its operator property (one schema)."""
    lo, hi = _FIELDS[name].metadata["range"]
    return {"default": getattr(_DEFAULTS, name), "min": lo, "max": hi}


class ImportSettingsProps:
    """The :class:`~.look.ImportSettings` fields as operator properties (same names)."""

    scale: FloatProperty(name="Scale", description="Blender units per millimetre (0.001: real size)",
                         **_schema("scale"), precision=4, step=0.01)
    intensity: EnumProperty(
        name="Intensities", default="AUTO",
        items=[("AUTO", "Automatic", "Hounsfield window for CT in HU, robust percentiles otherwise"),
               ("HU", "HU window", "CT in Hounsfield units: map the HU window to density 0..1"),
               ("PERCENTILE", "Percentiles", "Uncalibrated data: map two percentiles of the values to 0..1")])
    hu_low: FloatProperty(name="HU low", **_schema("hu_low"))
    hu_high: FloatProperty(name="HU high", **_schema("hu_high"))
    percentile_low: FloatProperty(name="Low percentile", **_schema("percentile_low"))
    percentile_high: FloatProperty(name="High percentile", **_schema("percentile_high"))
    air_threshold: FloatProperty(name="Air threshold", description="Density below this is empty air "
                                 "(inactive voxels, not stored)", **_schema("air_threshold"))
    smoothing: FloatProperty(name="Normal smoothing", description="Gaussian sigma of the gradient, in voxels",
                             **_schema("smoothing"))
    orientation: EnumProperty(name="Orientation", items=_ORIENTATIONS, default="FILE",
                              description="Override the file's axis directions (for files whose metadata is wrong)")
    keep_origin: BoolProperty(name="Keep scanner origin", default=_DEFAULTS.keep_origin,
                              description="Place the scan at its patient coordinates instead of the world origin")
    filter: EnumProperty(
        name="3D filter", default="NONE",
        description="Abstraction filter on the density, computed once at import into an extra grid that "
                    "levels can use (Levels > Abstraction > 3D-filtered)",
        items=[("NONE", "None", "No filtered grid"), ("BOX", "Box blur", "Mean over a cube"),
               ("BILATERAL", "Bilateral", "Edge-preserving blur (slow on large scans)"),
               ("KUWAHARA", "Kuwahara", "Mean of the most uniform of 8 octant cubes: flattens, keeps edges")])
    filter_radius: FloatProperty(name="Filter radius", description="Voxels (bilateral: spatial sigma)",
                                 **_schema("filter_radius"))
    filter_normals: BoolProperty(name="Normals from filtered", default=_DEFAULTS.filter_normals,
                                 description="Also recompute normals from the filtered density")
    setup_scene: BoolProperty(name="Set up scene", default=True,
                              description="Set render settings for volume NPR and add a framing camera if there is none")

    def import_settings(self, series_id: str = "") -> ImportSettings:
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(ImportSettings)
                  if f.name != "series_id"}
        if values["orientation"] == "FILE":
            values["orientation"] = ""
        return ImportSettings(**values, series_id=series_id).validate()

    def draw_settings(self, layout):
        col = layout.column()
        col.use_property_split = True
        col.prop(self, "scale")
        col.prop(self, "intensity")
        if self.intensity != "PERCENTILE":
            sub = col.column(align=True)
            sub.prop(self, "hu_low")
            sub.prop(self, "hu_high")
        if self.intensity != "HU":
            sub = col.column(align=True)
            sub.prop(self, "percentile_low")
            sub.prop(self, "percentile_high")
        col.prop(self, "air_threshold")
        col.prop(self, "smoothing")
        col.prop(self, "orientation")
        col.prop(self, "keep_origin")
        col.prop(self, "filter")
        if self.filter != "NONE":
            col.prop(self, "filter_radius")
            col.prop(self, "filter_normals")
        col.prop(self, "setup_scene")


class _ModalImport:
    """Shared modal machinery: ``start(context, paths, settings)`` from execute()."""

    def start(self, context, paths, settings):
        cache_dir = prefs.cache_dir_for(context)
        job = ImportJob(paths, settings, cache_dir)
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

    def finish_import(self, context, results):
        return add_scan_objects(context, results, self.setup_scene)

    def _status(self, context, text):
        if context.workspace is not None:
            context.workspace.status_text_set(text)

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
            self._status(context, "Cancelling import...")
            return {"RUNNING_MODAL"}   # Esc is ours while importing
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if not job.done:
            context.window_manager.progress_update(int(job.progress.fraction * 100))
            self._status(context, f"NPR Anatomy: {job.progress.message} "
                         f"({job.progress.fraction * 100:.0f}%)  -  Esc to cancel")
            return {"RUNNING_MODAL"}
        self._end_modal(context)
        return self._complete(context, job)

    def _end_modal(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        self._status(context, None)

    def cancel(self, context):  # Blender calls this if the operator is stopped from outside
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


_series_cache: dict = {}


def _dicom_folder_of(props) -> str:
    """The DICOM folder an import names (a folder, or a .dcm file in it), else ''."""
    path = bpy.path.abspath(props.filepath) if props.filepath else ""
    if path and os.path.isdir(path):
        return path
    if path and path.lower().endswith((".dcm", ".ima")):
        return os.path.dirname(path)
    if not path and props.directory and os.path.isdir(bpy.path.abspath(props.directory)):
        if not [f.name for f in props.files if f.name]:
            return bpy.path.abspath(props.directory)
    return ""


def _series_items(self, context):
    folder = _dicom_folder_of(self)
    if not folder:
        return [("LARGEST", "(not a DICOM folder)", "")]
    if folder not in _series_cache:
        try:
            series = list_dicom_series(folder)
        except Exception:  # the enum callback must never raise
            series = []
        _series_cache[folder] = [("LARGEST", f"Largest series ({series[0][1]} slices)" if series else "No series found", "")] + [
            (sid, f"{n} slices {desc}".strip(), sid) for sid, n, desc in series]
    return _series_cache[folder]


class NPR_ANATOMY_OT_import_scan(_ModalImport, ImportSettingsProps, bpy.types.Operator, ImportHelper):
    """Import a CT/MRI scan (MetaImage, NRRD, NIfTI, DICOM folder) as a volume for NPR rendering"""

    bl_idname = "npr_anatomy.import_scan"
    bl_label = "Import Medical Scan"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ""
    filter_glob: StringProperty(default=FILE_FILTER, options={"HIDDEN"})
    filepath: StringProperty(subtype="FILE_PATH", options={"SKIP_SAVE"})
    directory: StringProperty(subtype="DIR_PATH", options={"SKIP_SAVE"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN", "SKIP_SAVE"})
    series: EnumProperty(name="DICOM series", items=_series_items,
                         description="Which series to import when the folder holds several")
    series_id: StringProperty(name="Series ID", description="DICOM series to import (scripts); empty: the "
                              "one chosen above, or the largest", options={"SKIP_SAVE"})

    def dicom_folder(self) -> str:
        return _dicom_folder_of(self)

    def paths(self) -> list[str]:
        folder = self.dicom_folder()
        if folder:
            return [folder]
        directory = bpy.path.abspath(self.directory) if self.directory else ""
        names = [f.name for f in self.files if f.name]
        if directory and names:
            return [os.path.join(directory, n) for n in names]
        return [bpy.path.abspath(self.filepath)] if self.filepath else []

    def invoke(self, context, event):
        if not self.properties.is_property_set("scale"):
            self.scale = prefs.default_scale(context)
        if self.filepath or (self.directory and len(self.files)):
            # dropped on the viewport (FileHandler): show the options, then import
            return context.window_manager.invoke_props_dialog(self, confirm_text="Import")
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def draw(self, context):
        layout = self.layout
        if self.dicom_folder():
            layout.prop(self, "series")
        self.draw_settings(layout)

    def execute(self, context):
        paths = self.paths()
        if not paths:
            self.report({"ERROR"}, "No scan chosen: pick a scan file, or a DICOM folder")
            return {"CANCELLED"}
        for p in paths:
            if not (os.path.isdir(p) or has_scan_extension(p) or os.path.exists(p)):
                self.report({"ERROR"}, f"{p}: file not found")
                return {"CANCELLED"}
        try:
            chosen = self.series if self.dicom_folder() and self.series != "LARGEST" else ""
            settings = self.import_settings(self.series_id or chosen)
        except NprAnatomyError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return self.start(context, paths, settings)


class NPR_ANATOMY_OT_add_sample(_ModalImport, bpy.types.Operator):
    """Add one of the CT scans bundled with NPR Anatomy"""

    bl_idname = "npr_anatomy.add_sample"
    bl_label = "Add Sample Scan"
    bl_options = {"REGISTER", "UNDO"}

    sample: EnumProperty(name="Sample", default=samples.DEFAULT_SAMPLE,
                         items=[(s.key, s.label, s.description) for s in samples.SAMPLES.values()])
    setup_scene: BoolProperty(name="Set up scene", default=True)

    def execute(self, context):
        s = samples.SAMPLES[self.sample]
        settings = ImportSettings(scale=prefs.default_scale(context), orientation=s.orientation)
        return self.start(context, [s.path], settings)


class NPR_ANATOMY_OT_reimport_scan(_ModalImport, ImportSettingsProps, bpy.types.Operator):
    """Import the active scan again with other settings (intensity window, smoothing, orientation...),
    keeping its look and place"""

    bl_idname = "npr_anatomy.reimport_scan"
    bl_label = "Re-import with Other Settings"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and bool(scene_mod.scan_meta(obj).get("source"))

    def invoke(self, context, event):
        current = scene_mod.scan_meta(context.active_object).get("settings", {})
        for key, value in current.items():
            if key == "orientation":
                value = value or "FILE"
            if key in self.bl_rna.properties.keys() and key != "series_id":
                setattr(self, key, value)
        self.setup_scene = False
        return context.window_manager.invoke_props_dialog(self, confirm_text="Re-import")

    def draw(self, context):
        self.draw_settings(self.layout)

    def execute(self, context):
        obj = context.active_object
        meta = scene_mod.scan_meta(obj)
        self._target = obj.name
        try:
            settings = self.import_settings(meta.get("settings", {}).get("series_id", ""))
        except NprAnatomyError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return self.start(context, [meta["source"]], settings)

    def finish_import(self, context, results):
        from . import props

        obj = bpy.data.objects.get(self._target)
        if obj is None:
            raise NprAnatomyError(f"the object {self._target!r} was removed during the re-import")
        look = props.read_look(obj) if getattr(obj, props.ROOT).initialized else Look()
        return [scene_mod.replace_scan_data(obj, results[0], look)]


class NPR_ANATOMY_FH_scan(bpy.types.FileHandler):
    bl_idname = "NPR_ANATOMY_FH_scan"
    bl_label = "Medical scan (NPR Anatomy)"
    bl_import_operator = "npr_anatomy.import_scan"
    bl_file_extensions = ";".join(SCAN_EXTENSIONS)

    @classmethod
    def poll_drop(cls, context):
        return context.area is not None and context.area.type == "VIEW_3D"


class NPR_ANATOMY_MT_add_sample(bpy.types.Menu):
    bl_idname = "NPR_ANATOMY_MT_add_sample"
    bl_label = "Sample Scan (NPR Anatomy)"

    def draw(self, context):
        for s in samples.SAMPLES.values():
            self.layout.operator(NPR_ANATOMY_OT_add_sample.bl_idname, text=s.label).sample = s.key


def _menu_import(self, context):
    self.layout.operator(NPR_ANATOMY_OT_import_scan.bl_idname, text="Medical scan (NPR Anatomy)")
    self.layout.menu(NPR_ANATOMY_MT_add_sample.bl_idname, text="Sample scan (NPR Anatomy)")


def _menu_add(self, context):
    self.layout.menu(NPR_ANATOMY_MT_add_sample.bl_idname, icon="VOLUME_DATA")


CLASSES = [NPR_ANATOMY_OT_import_scan, NPR_ANATOMY_OT_add_sample, NPR_ANATOMY_OT_reimport_scan, NPR_ANATOMY_FH_scan,
           NPR_ANATOMY_MT_add_sample]


def register_extra():
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.VIEW3D_MT_add.append(_menu_add)


def unregister_extra():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    bpy.types.VIEW3D_MT_add.remove(_menu_add)
    for job in list(_running_jobs):
        job.cancel()
        job.thread.join(timeout=30)
        job.finish()
    _series_cache.clear()
