# SPDX-License-Identifier: GPL-3.0-or-later
"""Import operators (a scan, a sample, a re-import), menu entries and the drag-and-drop file handler:
thin layers over the import job (``import_job``)."""

from __future__ import annotations

import os

import bpy
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..core.errors import NprAnatomyError
from ..io import samples
from ..io.import_settings import ImportSettings
from ..io.readers import list_dicom_series
from ..io.scan_files import FILE_FILTER, SCAN_EXTENSIONS, has_scan_extension
from ..scene import scan_object
from . import prefs
from .import_job import ImportSettingsProps, ModalImport, ModalReimport, running_jobs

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
        largest = f"Largest series ({series[0][1]} slices)" if series else "No series found"
        _series_cache[folder] = [("LARGEST", largest, "")] + [
            (sid, f"{n} slices {desc}".strip(), sid) for sid, n, desc in series
        ]
    return _series_cache[folder]


def _label_map_prop(extra: str = "") -> object:
    return StringProperty(
        name="Label map",
        subtype="FILE_PATH",
        options={"SKIP_SAVE"},
        description="The scan's segmentation, for label levels: a label map (NIfTI, NRRD, "
        "MetaImage; names from the JSON beside it or a .seg.nrrd header) or a "
        "folder of masks, one structure per file" + extra,
    )


class NPR_ANATOMY_OT_import_scan(ModalImport, ImportSettingsProps, bpy.types.Operator, ImportHelper):
    """Import a CT/MRI scan (MetaImage, NRRD, NIfTI, DICOM folder) as a volume for NPR rendering"""

    bl_idname = "npr_anatomy.import_scan"
    bl_label = "Import Medical Scan"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ""
    filter_glob: StringProperty(default=FILE_FILTER, options={"HIDDEN"})
    filepath: StringProperty(
        subtype="FILE_PATH",
        options={"SKIP_SAVE"},
        description="The scan file (a file of a DICOM series reads its folder)",
    )
    directory: StringProperty(
        subtype="DIR_PATH", options={"SKIP_SAVE"}, description="A DICOM folder (its largest series, or the one chosen)"
    )
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN", "SKIP_SAVE"})
    series: EnumProperty(
        name="DICOM series", items=_series_items, description="Which series to import when the folder holds several"
    )
    series_id: StringProperty(
        name="Series ID",
        description="DICOM series to import (scripts); empty: the one chosen above, or the largest",
        options={"SKIP_SAVE"},
    )
    label_map: _label_map_prop()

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

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if not self.properties.is_property_set("scale"):
            self.scale = prefs.default_scale(context)
        if self.filepath or (self.directory and len(self.files)):
            # dropped on the viewport (FileHandler): show the options, then import
            return context.window_manager.invoke_props_dialog(self, confirm_text="Import")
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        if self.dicom_folder():
            layout.prop(self, "series")
        layout.prop(self, "label_map")
        self.draw_settings(layout)

    def execute(self, context: bpy.types.Context) -> set[str]:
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
        if self.label_map and len(paths) > 1:
            self.report({"ERROR"}, "A label map belongs to one scan: import one scan with it")
            return {"CANCELLED"}
        labels = {"labels": bpy.path.abspath(self.label_map)} if self.label_map else None
        return self.start(context, paths, settings, labels)


class NPR_ANATOMY_OT_add_sample(ModalImport, bpy.types.Operator):
    """Add one of the CT scans bundled with NPR Anatomy"""

    bl_idname = "npr_anatomy.add_sample"
    bl_label = "Add Sample Scan"
    bl_options = {"REGISTER", "UNDO"}

    sample: EnumProperty(
        name="Sample",
        default=samples.DEFAULT_SAMPLE,
        description="Which bundled scan",
        items=[(s.key, s.label, s.description) for s in samples.SAMPLES.values()],
    )
    setup_scene: BoolProperty(
        name="Set up scene", default=True, description="Set render settings for volume NPR and add a framing camera"
    )

    def execute(self, context: bpy.types.Context) -> set[str]:
        s = samples.SAMPLES[self.sample]
        settings = ImportSettings(scale=prefs.default_scale(context), modality=s.modality)
        return self.start(context, [s.path], settings)


class NPR_ANATOMY_OT_reimport_scan(ModalReimport, ImportSettingsProps, bpy.types.Operator):
    """Import the active scan again with other settings (intensity window, smoothing, orientation...),
    keeping its look and place"""

    bl_idname = "npr_anatomy.reimport_scan"
    bl_label = "Re-import with Other Settings"
    bl_options = {"REGISTER", "UNDO"}

    label_map: _label_map_prop("; empty: the one it was imported with")

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        obj = context.active_object
        return obj is not None and bool(scan_object.scan_meta(obj).get("source"))

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        info = scan_object.scan_info(context.active_object)
        self.set_import_settings(info.settings)
        look = getattr(context.active_object, "npr_anatomy", None)
        if look is not None and getattr(look.look, "brain_mask", False):  # the look asks for the brain mask
            self.brain_mask = True
        self.label_map = info.label_sources.get("labels", "")
        self.setup_scene = False
        return context.window_manager.invoke_props_dialog(self, confirm_text="Re-import")

    def draw(self, context: bpy.types.Context) -> None:
        self.layout.prop(self, "label_map")
        self.draw_settings(self.layout)

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = context.active_object
        meta = scan_object.scan_meta(obj)
        self._target = obj.name
        try:
            settings = self.import_settings(meta.get("settings", {}).get("series_id", ""))
        except NprAnatomyError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        labels = scan_object.scan_info(obj).label_sources
        if self.label_map and bpy.path.abspath(self.label_map) != labels.get("labels", ""):  # another one
            labels = {"labels": bpy.path.abspath(self.label_map)}
        return self.start(context, [meta["source"]], settings, labels)


class NPR_ANATOMY_FH_scan(bpy.types.FileHandler):
    bl_idname = "NPR_ANATOMY_FH_scan"
    bl_label = "Medical scan (NPR Anatomy)"
    bl_import_operator = "npr_anatomy.import_scan"
    bl_file_extensions = ";".join(SCAN_EXTENSIONS)

    @classmethod
    def poll_drop(cls, context: bpy.types.Context) -> bool:
        return context.area is not None and context.area.type == "VIEW_3D"


class NPR_ANATOMY_MT_add_sample(bpy.types.Menu):
    bl_idname = "NPR_ANATOMY_MT_add_sample"
    bl_label = "Sample Scan (NPR Anatomy)"

    def draw(self, context: bpy.types.Context) -> None:
        for s in samples.SAMPLES.values():
            self.layout.operator(NPR_ANATOMY_OT_add_sample.bl_idname, text=s.label).sample = s.key


def _menu_import(self, context):
    self.layout.operator(NPR_ANATOMY_OT_import_scan.bl_idname, text="Medical scan (NPR Anatomy)")
    self.layout.menu(NPR_ANATOMY_MT_add_sample.bl_idname, text="Sample scan (NPR Anatomy)")


def _menu_add(self, context):
    self.layout.menu(NPR_ANATOMY_MT_add_sample.bl_idname, icon="VOLUME_DATA")


CLASSES = [
    NPR_ANATOMY_OT_import_scan,
    NPR_ANATOMY_OT_add_sample,
    NPR_ANATOMY_OT_reimport_scan,
    NPR_ANATOMY_FH_scan,
    NPR_ANATOMY_MT_add_sample,
]


def register_extra() -> None:
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.VIEW3D_MT_add.append(_menu_add)


def unregister_extra() -> None:
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    bpy.types.VIEW3D_MT_add.remove(_menu_add)
    for job in list(running_jobs):
        job.cancel()
        job.thread.join(timeout=30)
        job.finish()
    _series_cache.clear()
