# SPDX-License-Identifier: GPL-3.0-or-later
"""The panel's *Meshes*: the surfaces the look shows written as meshes (``outputs.meshes``), one surface
per timer tick so the UI answers (progress, Esc), into the folder set there. The settings live on the
scene (saved in the .blend). Nothing of the export stays in the file: every surface is made in a scratch
scene removed before the next tick, so there is nothing to undo (the operator pushes no undo step)."""

from __future__ import annotations

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty

from ..core.errors import NprAnatomyError
from ..outputs import mesh_surfaces
from ..outputs.meshes import MeshExport
from . import props
from .panels import _ScanPanel, active_scan

FOLDER, FACES, FORMATS = "npr_anatomy_mesh_folder", "npr_anatomy_mesh_faces", "npr_anatomy_mesh_formats"


def mesh_folder(scene: bpy.types.Scene) -> str:
    """The scene's mesh folder, absolute (``//`` = beside the .blend: refused while it is not saved)."""
    path = getattr(scene, FOLDER) or "//meshes"
    if path.startswith("//") and not bpy.data.filepath:
        raise NprAnatomyError(
            f"mesh folder {path} is relative to the .blend file: save the .blend first, or choose a folder"
        )
    return mesh_surfaces.check_folder(bpy.path.abspath(path))


class NPR_ANATOMY_OT_export_meshes(bpy.types.Operator):
    """Write each visible level's surface (each visible label's, for label levels) as a mesh in millimetres
    into the mesh folder: glTF binary, STL and OBJ, smoothed and decimated to the face count"""

    bl_idname = "npr_anatomy.export_meshes"
    bl_label = "Export Meshes"
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        return active_scan(context) is not None

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        scene = context.scene
        try:
            job = MeshExport(
                obj,
                props.read_look(obj),
                mesh_folder(scene),
                [f.lower() for f in sorted(getattr(scene, FORMATS))],
                getattr(scene, FACES),
            )
        except (NprAnatomyError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        if bpy.app.background or context.window is None:
            job.run()
            self.report({"INFO"}, self._summary(job))
            return {"FINISHED"}
        self._job = job
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.05, window=context.window)
        wm.progress_begin(0, len(job.surfaces))
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    @staticmethod
    def _summary(job: MeshExport) -> str:
        empty = f"; nothing where the look shows {', '.join(job.empty)}" if job.empty else ""
        return f"Wrote {len(job.written)} files for {job.done} surfaces into {job.folder}{empty}"

    def _end(self, context, text: str, level: str = "INFO") -> None:
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)
        self.report({level}, text)

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            self._end(context, f"Mesh export stopped after {job.done} of {len(job.surfaces)} surfaces", "WARNING")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            job.step()
        except (NprAnatomyError, OSError) as exc:
            self._end(context, f"Mesh export failed: {exc}", "ERROR")
            return {"CANCELLED"}
        context.window_manager.progress_update(job.done)
        if context.workspace is not None and not job.finished:
            context.workspace.status_text_set(
                f"NPR Anatomy: meshes {job.done} of {len(job.surfaces)} "
                f"({job.surfaces[job.done].name} next)  -  Esc to stop"
            )
        if not job.finished:
            return {"RUNNING_MODAL"}
        self._end(context, self._summary(job))
        return {"FINISHED"}


class NPR_ANATOMY_PT_meshes(_ScanPanel, bpy.types.Panel):
    bl_label = "Meshes"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: bpy.types.Context) -> None:
        col = self.layout.column()
        col.use_property_split = True
        col.prop(context.scene, FOLDER)
        col.prop(context.scene, FACES)
        row = col.row(align=True)
        row.prop(context.scene, FORMATS)
        self.layout.operator(NPR_ANATOMY_OT_export_meshes.bl_idname, icon="MESH_DATA")


CLASSES = [NPR_ANATOMY_OT_export_meshes, NPR_ANATOMY_PT_meshes]


def register_extra() -> None:
    lo, hi = mesh_surfaces.FACES_RANGE
    setattr(
        bpy.types.Scene,
        FOLDER,
        StringProperty(
            name="Folder",
            subtype="DIR_PATH",
            default="//meshes",
            options={"PATH_SUPPORTS_BLEND_RELATIVE"},
            description="Where Export Meshes writes the meshes (made if missing): LEVEL.glb, LEVEL.stl, LEVEL.obj per "
            "visible level, per label for label levels; // is the .blend's folder",
        ),
    )
    setattr(
        bpy.types.Scene,
        FACES,
        IntProperty(
            name="Faces",
            default=mesh_surfaces.DEFAULT_FACES,
            min=lo,
            max=hi,
            soft_max=500_000,
            description="Most triangles per mesh, after smoothing (Decimate)",
        ),
    )
    setattr(
        bpy.types.Scene,
        FORMATS,
        EnumProperty(
            name="Formats",
            options={"ENUM_FLAG"},
            default=set(f.upper() for f in mesh_surfaces.FORMATS),
            items=[
                ("GLB", "glTF", "glTF binary (.glb), in metres, Y up, with the level's colour: for the web"),
                ("STL", "STL", "STL in millimetres, Z up: for 3D printing"),
                ("OBJ", "OBJ", "OBJ in millimetres, Z up, with its .mtl colour"),
            ],
            description="The files written per surface",
        ),
    )


def unregister_extra() -> None:
    for name in (FOLDER, FACES, FORMATS):
        if hasattr(bpy.types.Scene, name):
            delattr(bpy.types.Scene, name)
