# SPDX-License-Identifier: GPL-3.0-or-later
"""The sidebar's Labels panel (scans imported with a label map): every label with its visibility, the
level that shows it, that level's colour and style; hidden labels and ghosting.

The list is a view of the look, not a second store: a label's visibility is the look's
``labels.hidden``, its level is whichever label level selects it (``label_maps.select``), and its
colour and style are that level's. The operators edit those look fields, so undo, Save Look and
config files see one description.
"""

from __future__ import annotations

import re

import bpy
from bpy.props import IntProperty, StringProperty

from ..io import label_maps
from ..scene.scan_object import scan_info
from . import props
from .panels import _ScanPanel, active_scan

DENSITY = -1  # "level" of a label no label level takes: the density levels draw it


def level_of(levels: object, names: dict, label_id: int) -> int:
    """The index of the first label level that selects ``label_id`` (DENSITY if none)."""
    for i, lv in enumerate(levels):
        if lv.labels and label_id in label_maps.select(names, lv.labels):
            return i
    return DENSITY


def _without(spec: str, name: str) -> str:
    """A label choice with ``name`` taken out (as a part, or with ``-name`` when a pattern selects it)."""
    parts = [s.strip() for s in re.split(r"[|,]", spec) if s.strip() and s.strip() != name]
    return " | ".join(parts)


def _with(spec: str, name: str) -> str:
    parts = [s.strip() for s in re.split(r"[|,]", spec) if s.strip() and s.strip() != f"-{name}"]
    return " | ".join(parts + [name])


class NPR_ANATOMY_PT_labels(_ScanPanel, bpy.types.Panel):
    bl_label = "Labels"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return super().poll(context) and bool(scan_info(active_scan(context)).label_names)

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        obj = active_scan(context)
        look = obj.npr_anatomy.look
        names = scan_info(obj).label_names
        hidden = label_maps.select(names, look.labels.hidden) if look.labels.hidden else set()
        col = layout.column()
        col.use_property_split = True
        col.prop(look.labels, "hidden")
        col.prop(look.labels, "ghosting", slider=True)
        if look.labels.ghosting > 0:
            col.prop(look.labels, "ghost_radius")
            if not (len(look.levels) and look.levels[0].labels):
                col.label(text="Ghosting needs a label level first (the focus)", icon="INFO")
        col = layout.column(align=True)
        for label_id, name in sorted(names.items(), key=lambda kv: kv[1]):
            row = col.row(align=True)
            shown = label_id not in hidden
            op = row.operator(
                "npr_anatomy.label_visibility", text="", emboss=False, icon="HIDE_OFF" if shown else "HIDE_ON"
            )
            op.label = name
            row.label(text=name)
            i = level_of(look.levels, names, label_id)
            if i == DENSITY:
                row.label(text="density levels")
            else:
                level = look.levels[i]
                if level.own_colour:
                    row.prop(level, "colour", text="")
                row.label(text=f"{level.name}: {level.shading.lower().replace('_', ' ')}")
            row.operator_menu_enum("npr_anatomy.label_level", "level", text="", icon="DOWNARROW_HLT").label = name


class NPR_ANATOMY_OT_label_visibility(bpy.types.Operator):
    """Show or hide one label (hidden labels' voxels are clear: the look's Hidden labels)"""

    bl_idname = "npr_anatomy.label_visibility"
    bl_label = "Show or Hide Label"
    bl_options = {"REGISTER", "UNDO"}

    label: StringProperty(name="Label", description="The label's name")

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return active_scan(context) is not None

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        look = obj.npr_anatomy.look
        names = scan_info(obj).label_names
        ids = label_maps.select(names, self.label)
        if not ids:
            self.report({"ERROR"}, f"{obj.name}: no label named {self.label!r}")
            return {"CANCELLED"}
        hidden = label_maps.select(names, look.labels.hidden) if look.labels.hidden else set()
        spec = look.labels.hidden
        if ids <= hidden:
            spec = _without(spec, self.label)
            if ids & label_maps.select(names, spec):  # a pattern still hides it: leave it out explicitly
                spec = _with(spec, f"-{self.label}")
        else:
            spec = _with(_without(spec, f"-{self.label}"), self.label)
        look.labels.hidden = spec  # applies the look
        return {"FINISHED"}


def _level_items(self, context):
    obj = active_scan(context)
    items = [("-1", "Density levels", "No label level: the density levels draw it")]
    if obj is not None:
        items += [
            (str(i), lv.name, f"Show it in the label level {lv.name}")
            for i, lv in enumerate(obj.npr_anatomy.look.levels)
            if lv.labels
        ]
    return items


class NPR_ANATOMY_OT_label_level(bpy.types.Operator):
    """Move a label to a label level (or back to the density levels)"""

    bl_idname = "npr_anatomy.label_level"
    bl_label = "Label Level"
    bl_options = {"REGISTER", "UNDO"}

    label: StringProperty(name="Label", description="The label's name")
    level: bpy.props.EnumProperty(name="Level", items=_level_items, description="The level that shows it")
    index: IntProperty(
        name="Level index",
        default=-2,
        description="Scripts: the level's index (-1: density levels)",
        options={"SKIP_SAVE"},
    )

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return active_scan(context) is not None

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        levels = obj.npr_anatomy.look.levels
        target = self.index if self.index != -2 else int(self.level)
        if target >= len(levels) or (target >= 0 and not levels[target].labels):
            self.report({"ERROR"}, f"{obj.name}: level {target} is not a label level")
            return {"CANCELLED"}
        names = scan_info(obj).label_names
        specs = {}  # every level's new choice first: nothing changes when one would be left empty
        for i, lv in enumerate(levels):
            if lv.labels and i != target:
                spec = _without(lv.labels, self.label)
                if label_maps.select(names, self.label) & label_maps.select(names, spec):
                    spec = _with(spec, f"-{self.label}")  # a pattern still takes it
                if not label_maps.select(names, spec):
                    self.report(
                        {"ERROR"}, f"{lv.name} would hold no label: move another label there first, or remove the level"
                    )
                    return {"CANCELLED"}
                specs[i] = spec
        if target >= 0:
            specs[target] = _with(_without(levels[target].labels, f"-{self.label}"), self.label)
        with props.suspended():  # one application at the end
            for i, spec in specs.items():
                levels[i].labels = spec
        props.apply(obj)
        return {"FINISHED"}


class _OnScan:
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return active_scan(context) is not None


class NPR_ANATOMY_OT_label_text_add(_OnScan, bpy.types.Operator):
    """Add a structure's label setting (its text, column, or not labelled) to the output's labels; with
    no name given, one for each structure of the label map and each level not yet listed"""

    bl_idname = "npr_anatomy.label_text_add"
    bl_label = "Add Label Texts"

    name: StringProperty(
        name="Structure", description="A label map name, a level's name or an empty's label", options={"SKIP_SAVE"}
    )

    def execute(self, context: bpy.types.Context) -> set[str]:
        obj = active_scan(context)
        p = obj.npr_anatomy
        items = p.output.labels.items
        if self.name:
            wanted = [self.name]
        else:
            wanted = sorted(scan_info(obj).label_names.values()) + [lv.name for lv in p.look.levels if not lv.labels]
        have = {it.name for it in items}
        for name in wanted:
            if name not in have:
                items.add().name = name
        return {"FINISHED"}


class NPR_ANATOMY_OT_label_text_remove(_OnScan, bpy.types.Operator):
    """Remove a structure's label setting (the structure is labelled as the labels' defaults say)"""

    bl_idname = "npr_anatomy.label_text_remove"
    bl_label = "Remove Label Text"

    index: IntProperty(name="Index", default=0, min=0, description="Which label text of the list to remove")

    def execute(self, context: bpy.types.Context) -> set[str]:
        items = active_scan(context).npr_anatomy.output.labels.items
        if self.index >= len(items):
            return {"CANCELLED"}
        items.remove(self.index)
        return {"FINISHED"}


CLASSES = [
    NPR_ANATOMY_PT_labels,
    NPR_ANATOMY_OT_label_visibility,
    NPR_ANATOMY_OT_label_level,
    NPR_ANATOMY_OT_label_text_add,
    NPR_ANATOMY_OT_label_text_remove,
]
