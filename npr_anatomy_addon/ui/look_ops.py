# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators that edit a scan's look: points and levels, presets (load/save a look file), and
"Edit with NPR Anatomy". Thin: each reads the look, changes it with a plain function, stores it."""

from __future__ import annotations

import os
from typing import Any

import bpy
from bpy.app.handlers import persistent
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from .. import api
from ..core.errors import NprAnatomyError
from ..look import image_refs
from ..look.levels import MAX_LEVELS, LevelStyle
from ..look.model import LookError
from ..look.placement import modality_note
from ..look.transfer import TFPoint
from ..scene import camera
from ..scene.scan_object import scan_info
from . import look_library, prefs, props
from .panel_state import refused
from .panels import active_scan, look_label


class _ScanOperator:
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return active_scan(context) is not None


class _LookEdit(_ScanOperator):
    """Read the look, ``edit(look, props)`` it (returns the new active index, or a message to
    refuse with), store it."""

    active_attr = ""

    def execute(self, context):
        obj = active_scan(context)
        p = obj.npr_anatomy
        try:
            look = props.read_look(obj)
        except LookError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        result = self.edit(look, p)
        if isinstance(result, str):
            self.report({"ERROR"}, result)
            return {"CANCELLED"}
        if result is None:
            return {"CANCELLED"}
        props.store(obj, look)
        setattr(p, self.active_attr, result)
        return {"FINISHED"}


class NPR_ANATOMY_OT_use_settings(_ScanOperator, bpy.types.Operator):
    """Edit this scan with the NPR Anatomy panel (settings taken from its material)"""

    bl_idname = "npr_anatomy.use_settings"
    bl_label = "Edit with NPR Anatomy"

    def execute(self, context: bpy.types.Context) -> set[str]:
        props.ensure(active_scan(context))
        return {"FINISHED"}


ISOLATED_KEY = "npr_anatomy_isolated"  # scene property: the objects Isolate hid in the viewport


class NPR_ANATOMY_OT_frame_scan(_ScanOperator, bpy.types.Operator):
    """Point the NPR Anatomy camera at this scan (the Render panel's view) and make it the scene's camera"""

    bl_idname = "npr_anatomy.frame_scan"
    bl_label = "Frame"

    def execute(self, context: bpy.types.Context) -> set[str]:
        props.frame(context.scene, active_scan(context))
        return {"FINISHED"}


class NPR_ANATOMY_OT_isolate_scan(_ScanOperator, bpy.types.Operator):
    """Show only this scan in the viewport (cameras and lights stay); again: show everything again"""

    bl_idname = "npr_anatomy.isolate_scan"
    bl_label = "Isolate"

    def execute(self, context: bpy.types.Context) -> set[str]:
        scene, obj = context.scene, active_scan(context)
        hidden = list(scene.get(ISOLATED_KEY, []))
        if hidden:
            for name in hidden:
                other = scene.objects.get(name)
                if other is not None:
                    other.hide_set(False)
            del scene[ISOLATED_KEY]
            return {"FINISHED"}
        for other in context.view_layer.objects:
            if other != obj and other.type not in ("CAMERA", "LIGHT") and other.visible_get():
                other.hide_set(True)
                hidden.append(other.name)
        scene[ISOLATED_KEY] = hidden
        return {"FINISHED"}


class NPR_ANATOMY_OT_point_add(_LookEdit, bpy.types.Operator):
    """Add a transfer-function control point"""

    bl_idname = "npr_anatomy.point_add"
    bl_label = "Add Point"
    active_attr = "active_point"

    def edit(self, look: Any, p):
        pts = look.transfer_function.extra_points
        pts.append(TFPoint(0.5, (1.0, 1.0, 1.0), 0.0))
        return len(pts) - 1


class NPR_ANATOMY_OT_point_remove(_LookEdit, bpy.types.Operator):
    """Remove the selected transfer-function control point"""

    bl_idname = "npr_anatomy.point_remove"
    bl_label = "Remove Point"
    active_attr = "active_point"

    def edit(self, look: Any, p):
        pts = look.transfer_function.extra_points
        if not pts:
            return None
        pts.pop(min(p.active_point, len(pts) - 1))
        return max(0, min(p.active_point, len(pts) - 1))


class NPR_ANATOMY_OT_level_add(_LookEdit, bpy.types.Operator):
    """Split the selected level in two at the middle of its density range"""

    bl_idname = "npr_anatomy.level_add"
    bl_label = "Add Level"
    active_attr = "active_level"

    def edit(self, look: Any, p):
        if len(look.levels) >= MAX_LEVELS:
            return f"At most {MAX_LEVELS} levels"
        i = min(p.active_level, len(look.levels) - 1)
        top = look.levels[i - 1].min_density if i > 0 else 1.0
        new = LevelStyle(name=f"level {len(look.levels) + 1}", min_density=(look.levels[i].min_density + top) / 2)
        new.contours.gradient_gate = 0.0
        look.levels.insert(i, new)
        return i


class NPR_ANATOMY_OT_level_remove(_LookEdit, bpy.types.Operator):
    """Remove the selected level (its densities join the level below, or above for the last)"""

    bl_idname = "npr_anatomy.level_remove"
    bl_label = "Remove Level"
    active_attr = "active_level"

    def edit(self, look: Any, p):
        if len(look.levels) < 2:
            return "A look needs at least one level"
        i = min(p.active_level, len(look.levels) - 1)
        look.levels.pop(i)
        look.levels[-1].min_density = 0.0
        return max(0, min(i, len(look.levels) - 1))


class NPR_ANATOMY_OT_add_cutter(_ScanOperator, bpy.types.Operator):
    """Add an empty at the scan's centre that cuts it open (a plane: its +Z side is cut away; a box: its
    inside), and turn the cutaway on; move, rotate, scale or keyframe the empty to move the cut"""

    bl_idname = "npr_anatomy.add_cutter"
    bl_label = "Add Cutter"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        cut = obj.npr_anatomy.look.cutaway
        lo, hi = camera.world_bounds(obj, "tissue_bounds")
        empty = bpy.data.objects.new(f"{obj.name} Cutter", None)
        empty.empty_display_type = "CUBE" if cut.shape == "BOX" else "SINGLE_ARROW"
        empty.empty_display_size = 0.25 * max(hi - lo)
        empty.location = (lo + hi) / 2
        for coll in obj.users_collection[:1] or [context.scene.collection]:
            coll.objects.link(empty)
        with props.suspended():
            cut.cutter = empty.name
        cut.enabled = True  # applies the look (the material is rebuilt with the cut)
        self.report({"INFO"}, f"Added {empty.name}: move it to move the cut")
        return {"FINISHED"}


class NPR_ANATOMY_OT_load_look(_ScanOperator, bpy.types.Operator, ImportHelper):
    """Apply the look, camera and output of an illustration config file (.toml) to this scan"""

    bl_idname = "npr_anatomy.load_look"
    bl_label = "Load Look"

    filename_ext = ".toml"
    filter_glob: StringProperty(default="*.toml", options={"HIDDEN"})

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if self.filepath:
            return self.execute(context)
        return ImportHelper.invoke(self, context, event)

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        try:
            ill = api.load_look(bpy.path.abspath(self.filepath), allow_outside=prefs.allow_outside_files(context))
        except NprAnatomyError as exc:
            if "outside its own folder" in str(exc):  # the panel says so until a look loads
                refused[obj.name] = str(exc)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        refused.pop(obj.name, None)
        props.store(obj, ill.look, ill.camera, ill.output)
        err = props.error(obj)
        outside = image_refs.outside(ill.look, os.path.dirname(bpy.path.abspath(self.filepath)))
        note = modality_note(ill.look, scan_info(obj).meta, obj.name)
        if err:
            self.report({"WARNING"}, f"Look loaded, but not applied: {err}")
        elif note:
            self.report({"WARNING"}, f"Applied look {look_label(self.filepath)}; {note}")
        elif outside:
            self.report(
                {"WARNING"},
                f"Applied look {look_label(self.filepath)}; it uses files outside its folder "
                f"(allowed in the preferences): {', '.join(outside)}",
            )
        else:
            self.report({"INFO"}, f"Applied look {look_label(self.filepath)}")
        return {"FINISHED"}


class NPR_ANATOMY_OT_save_look(_ScanOperator, bpy.types.Operator, ExportHelper):
    """Save this scan's look, camera and output as a look file (.toml): portable, it holds no scan, so it
    applies to any scan (Load Look, or the command line's render LOOK --scan SCAN)"""

    bl_idname = "npr_anatomy.save_look"
    bl_label = "Save Look"
    bl_options = {"REGISTER"}

    filename_ext = ".toml"
    filter_glob: StringProperty(default="*.toml", options={"HIDDEN"})

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if not self.filepath:  # the user's look library (the presets menu lists it)
            name = bpy.path.clean_name(active_scan(context).name) + "_look.toml"
            self.filepath = os.path.join(look_library.folder(context), name)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        path = bpy.path.abspath(self.filepath)
        try:
            api.save_look(path, obj)
        except (OSError, LookError) as exc:
            self.report({"ERROR"}, f"Could not save {path}: {exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Saved {path}")
        return {"FINISHED"}


CLASSES = [
    NPR_ANATOMY_OT_use_settings,
    NPR_ANATOMY_OT_frame_scan,
    NPR_ANATOMY_OT_isolate_scan,
    NPR_ANATOMY_OT_point_add,
    NPR_ANATOMY_OT_point_remove,
    NPR_ANATOMY_OT_level_add,
    NPR_ANATOMY_OT_level_remove,
    NPR_ANATOMY_OT_load_look,
    NPR_ANATOMY_OT_save_look,
    NPR_ANATOMY_OT_add_cutter,
]


@persistent
def _forget_refusals(*_args: object) -> None:
    refused.clear()  # another file: its objects are not the ones refused


def register_extra() -> None:
    bpy.app.handlers.load_post.append(_forget_refusals)


def unregister_extra() -> None:
    if _forget_refusals in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_forget_refusals)
    refused.clear()
