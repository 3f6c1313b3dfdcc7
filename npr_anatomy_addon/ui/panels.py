# SPDX-License-Identifier: GPL-3.0-or-later
"""The sidebar (N panel, tab "NPR Anatomy") of the 3D viewport.

Panels draw the properties of ``props.py``; what each style, level part and image-space effect
shows comes from its own module in the registries (``shader_nodes.styles``, ``shader_nodes.effects``),
drawn from the same schema that generated the properties.
"""

from __future__ import annotations

import os
import textwrap
from typing import Any

import bpy

from ..io import samples, tissue_classes
from ..look.model import Lighting, LookError
from ..look.placement import placed
from ..outputs import marks
from ..scene import scan_object
from ..scene.scan_object import scan_info
from ..siblings import effects, kinds, schema
from . import live_engine, look_library, props, tf_plot, tf_widget
from .level_draw import draw_level, placed_text
from .panel_state import refused

CATEGORY = "NPR Anatomy"


def active_scan(context: bpy.types.Context) -> bpy.types.Object | None:
    obj = getattr(context, "active_object", None)
    return obj if props.is_scan(obj) else None


def plot_preview(obj: bpy.types.Object) -> Any:
    """The preview (icon) showing ``obj``'s transfer function."""
    info = scan_info(obj)
    look = props.read_look(obj, validate=False)
    try:
        look = placed(look, info.meta, obj.name)  # where the classes put the peaks and levels
    except LookError:
        pass
    return tf_plot.plot_preview(props.previews(), obj.name, look, info.histogram)


def shipped_looks() -> list:
    return samples.shipped_looks()


def look_label(path: str) -> str:
    return os.path.splitext(os.path.basename(path))[0].replace("_", " ").capitalize()


class _Panel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = CATEGORY


class _ScanPanel(_Panel):
    bl_parent_id = "NPR_ANATOMY_PT_main"

    @classmethod
    def poll(cls, context):
        obj = active_scan(context)
        return obj is not None and obj.npr_anatomy.initialized


def _draw_scan_info(layout, obj):
    info = scan_info(obj)
    box = layout.box()
    col = box.column(align=True)
    col.label(text=obj.name, icon="VOLUME_DATA")
    col.label(text=f"File: {os.path.basename(info.source.rstrip('/'))}")
    col.label(text="Voxels: " + " x ".join(str(s) for s in info.size))
    col.label(text="Spacing: " + " x ".join(f"{s:.3g}" for s in info.spacing) + " mm")
    m, unit = info.mapping, info.unit or "units"
    vmin, vmax = info.value_range
    col.label(text=f"Values: {vmin:.6g} .. {vmax:.6g} {unit}")
    col.label(text=f"Density 0..1 = {m.get('low', 0):.6g} .. {m.get('high', 1):.6g} {unit} ({m.get('mode', '')})")
    col.label(text=f"Modality: {kinds.choice_label(info.meta.get('modality', 'OTHER'))}")
    classes = tissue_classes.classes_text(info.meta.get("classes", {}), info.unit)
    if classes:
        col.label(text=classes)
    cam = obj.users_scene[0].camera if obj.users_scene else None
    if cam is not None:
        sub = box.column(align=True)
        sub.label(text=f"Seen by {cam.name}:", icon="ORIENTATION_VIEW")
        for line in marks.words(marks.screen_axes(obj, cam)):
            sub.label(text="    " + line)
    row = box.row(align=True)
    row.operator("npr_anatomy.frame_scan", icon="VIEW_CAMERA")
    isolated = bool(obj.users_scene and obj.users_scene[0].get("npr_anatomy_isolated"))
    row.operator(
        "npr_anatomy.isolate_scan",
        text="Show All" if isolated else "Isolate",
        icon="HIDE_OFF" if isolated else "HIDE_ON",
    )
    gone = scan_object.missing_grid_text(obj)
    if gone:
        col = box.column(align=True)
        col.alert = True
        col.label(text="Grid file missing: the scan renders empty", icon="ERROR")
        for line in textwrap.wrap(gone, 48):
            col.label(text=line)
    if gone:
        col.operator("npr_anatomy.restore_grids", icon="FILE_REFRESH")
    box.operator("npr_anatomy.reimport_scan", icon="FILE_REFRESH")


class NPR_ANATOMY_PT_main(_Panel, bpy.types.Panel):
    bl_label = "NPR Anatomy"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        row = layout.row(align=True)
        row.operator("npr_anatomy.import_scan", text="Import Scan", icon="IMPORT")
        row.menu("NPR_ANATOMY_MT_add_sample", text="Add Sample", icon="VOLUME_DATA")
        obj = active_scan(context)
        live_engine.draw(layout, context, obj)
        if obj is None:
            layout.label(text="Select a scan object, or import a scan", icon="INFO")
            return
        if not obj.npr_anatomy.initialized:
            layout.operator("npr_anatomy.use_settings", icon="MODIFIER")
            return
        _draw_scan_info(layout, obj)
        if obj.name in refused:
            col = layout.column(align=True)
            col.alert = True
            col.label(text="Look refused: it asks for a file outside its folder", icon="ERROR")
            for line in textwrap.wrap(refused[obj.name].split(": ", 1)[-1], 48):
                col.label(text=line)
            col.label(text="Allow it: Preferences > Add-ons > NPR Anatomy > Looks may use outside files")
        err = props.error(obj)
        if err:
            row = layout.row()
            row.alert = True
            row.label(text=err, icon="ERROR")


class NPR_ANATOMY_UL_points(bpy.types.UIList):
    def draw_item(
        self,
        context: bpy.types.Context,
        layout: bpy.types.UILayout,
        data: Any,
        item: Any,
        icon: int,
        active_data: Any,
        active_propname: str,
        index: int = 0,
    ) -> None:
        row = layout.row(align=True)
        row.prop(item, "density", text="")
        row.prop(item, "opacity", text="")
        row.prop(item, "color", text="")


class NPR_ANATOMY_PT_transfer(_ScanPanel, bpy.types.Panel):
    bl_label = "Transfer Function"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        obj = active_scan(context)
        p = obj.npr_anatomy
        tf = p.look.transfer_function
        preview = plot_preview(obj)
        if preview is not None:
            layout.template_icon(icon_value=preview.icon_id, scale=8.0)
        tf_widget.draw(layout, obj)  # drag the points: the peaks and extra points follow
        info = scan_info(obj)
        col = layout.column(align=True)
        col.prop(tf, "shift", slider=True)
        col.prop(tf, "stretch", slider=True)
        if tf.shift:
            col.label(text=f"Shift = {info.to_units(tf.shift) - info.to_units(0.0):+.0f} {info.unit}".rstrip())
        for name in ("skin", "bone", "other"):
            peak = getattr(tf, name)
            box = layout.box()
            row = box.row()
            row.label(text=peak.name or name.capitalize())
            row.prop(peak, "opacity", slider=True)
            row.prop(peak, "color", text="")
            row = box.row(align=True)
            row.prop(peak, "center", slider=True)
            row.prop(peak, "width", slider=True)
            box.prop(peak, "at")
            box.prop(peak, "name")
            if peak.at:
                box.label(text=placed_text(peak.at, info, centre=True), icon="SNAP_ON")
            else:
                box.label(text=f"Centre = {info.to_units(peak.center):.0f} {info.unit}".rstrip())
        col = layout.column()
        col.use_property_split = True
        col.prop(tf, "opacity_scale")
        col.prop(p.look, "level_blend")
        layout.label(text="Extra points (density, opacity, colour)")
        row = layout.row()
        row.template_list("NPR_ANATOMY_UL_points", "", tf, "extra_points", p, "active_point", rows=2)
        sub = row.column(align=True)
        sub.operator("npr_anatomy.point_add", icon="ADD", text="")
        sub.operator("npr_anatomy.point_remove", icon="REMOVE", text="")


class NPR_ANATOMY_PT_levels(_ScanPanel, bpy.types.Panel):
    bl_label = "Levels"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        obj = active_scan(context)
        p = obj.npr_anatomy
        levels = p.look.levels
        row = layout.row(align=True)
        row.prop(p, "level_tab", expand=True)
        row.operator("npr_anatomy.level_add", icon="ADD", text="")
        row.operator("npr_anatomy.level_remove", icon="REMOVE", text="")
        if not len(levels):
            return
        i = min(p.active_level, len(levels) - 1)
        draw_level(layout, obj, levels[i], i, len(levels))


class NPR_ANATOMY_PT_lighting(_ScanPanel, bpy.types.Panel):
    bl_label = "Lighting"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        lighting = active_scan(context).npr_anatomy.look.lighting
        col = layout.column()
        col.use_property_split = True
        col.prop(lighting, "mode")
        if lighting.mode == "OBJECT":
            col.prop_search(lighting, "light", bpy.data, "objects")
        else:
            col.prop(lighting, "headlight_offset")
        schema.draw_settings(layout, lighting, Lighting, skip=("mode", "light", "headlight_offset"))


class NPR_ANATOMY_PT_cutaway(_ScanPanel, bpy.types.Panel):
    bl_label = "Cutaway"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_header(self, context: bpy.types.Context) -> None:
        self.layout.prop(active_scan(context).npr_anatomy.look.cutaway, "enabled", text="")

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        cut = active_scan(context).npr_anatomy.look.cutaway
        col = layout.column()
        col.use_property_split = True
        col.active = cut.enabled
        row = col.row(align=True)
        row.prop_search(cut, "cutter", bpy.data, "objects")
        row.operator("npr_anatomy.add_cutter", text="", icon="ADD")
        col.prop(cut, "shape")
        col.prop(cut, "cuts")
        if not cut.cutter:  # a look file's cutter: placed by the look (an empty "NAME Cutter" is made)
            col.prop(cut, "position")
            col.prop(cut, "direction")
            if cut.shape == "BOX":
                col.prop(cut, "size")
        layout.label(text="Move, rotate or keyframe the cutter: the cut follows", icon="INFO")


class NPR_ANATOMY_PT_post(_ScanPanel, bpy.types.Panel):
    bl_label = "Image Effects"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        post = active_scan(context).npr_anatomy.look.post
        for effect in effects.EFFECTS:
            effect.draw(layout, getattr(post, effect.attr))
        if any(getattr(post, e.attr).method != "NONE" for e in effects.EFFECTS):
            layout.label(text="Shows in renders (F12, Render Illustration), not in the viewport", icon="INFO")


def draw_label_texts(layout: bpy.types.UILayout, labels: object) -> None:
    """The output's label settings: on, column, size, and one row per structure's label."""
    col = layout.column()
    col.use_property_split = True
    col.prop(labels, "enabled")
    if not labels.enabled:
        return
    col.prop(labels, "side")
    col.prop(labels, "font_size")
    box = layout.box()
    for k, item in enumerate(labels.items):
        row = box.row(align=True)
        row.prop(item, "show", text="")
        row.prop(item, "name", text="")
        row.prop(item, "text", text="")
        row.prop(item, "side", text="")
        row.operator("npr_anatomy.label_text_remove", text="", icon="X").index = k
    box.operator("npr_anatomy.label_text_add", icon="ADD")


class NPR_ANATOMY_PT_render(_ScanPanel, bpy.types.Panel):
    bl_label = "Render"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        p = active_scan(context).npr_anatomy
        col = layout.column()
        col.use_property_split = True
        col.prop(p.look.render, "engine")
        col.prop(p.look.render, "quality")
        col.prop(p.look.render, "sample_factor")
        col.prop(p.look.render, "max_step")
        col.prop(p.look.render, "final_step")
        col.prop(p.look.render, "denoise")
        col.separator()
        for name in ("view", "azimuth", "elevation", "zoom", "fill"):
            col.prop(p.camera, name)
        col.separator()
        col.prop(p.output, "size")
        col.prop(p.output, "dpi")
        col.prop(p.output, "transparent")
        if not p.output.transparent:
            col.prop(p.output, "background_color")
        col.prop(p.output, "exr")
        col.prop(p.output, "svg")
        if p.output.svg:
            col.prop(p.output, "svg_raster")
            col.prop(p.output, "svg_regions")
            col.prop(p.output, "svg_varying_width")
        col.prop(p.output, "turntable")
        if p.output.turntable:
            col.prop(p.output, "preview")
        col.prop(p.output, "scale_bar")
        col.prop(p.output, "orientation_marker")
        col.prop(p.output, "record_scan_path")
        col.prop(p, "output_path")
        draw_label_texts(layout, p.output.labels)
        row = layout.row()
        row.operator("npr_anatomy.render_illustration", icon="RENDER_STILL")
        row.operator("npr_anatomy.export_line_art", icon="CURVE_BEZCURVE")


class NPR_ANATOMY_MT_presets(bpy.types.Menu):
    bl_idname = "NPR_ANATOMY_MT_presets"
    bl_label = "Looks"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.label(text="Shipped")
        for path in shipped_looks():
            layout.operator("npr_anatomy.load_look", text=look_label(path)).filepath = path
        mine = look_library.user_looks(context)
        layout.separator()
        layout.label(text="Yours" if mine else "Yours: Save Look... puts them here")
        for path in mine:
            layout.operator(
                "npr_anatomy.load_look", text=look_label(path), icon_value=look_library.icon(path)
            ).filepath = path


class NPR_ANATOMY_PT_presets(_ScanPanel, bpy.types.Panel):
    bl_label = "Presets"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.menu("NPR_ANATOMY_MT_presets", icon="PRESET")
        obj = active_scan(context)
        layout.prop(obj.npr_anatomy.look, "modality", text="Look made for")
        layout.prop(obj.npr_anatomy.look, "brain_mask")
        if obj.npr_anatomy.look.brain_mask and "brain" not in scan_info(obj).label_names.values():
            # the mask is found at import: the re-import dialog comes with it ticked
            layout.operator("npr_anatomy.reimport_scan", text="Find the Brain (Re-import)", icon="FILE_REFRESH")
        row = layout.row(align=True)
        row.operator("npr_anatomy.load_look", text="Load Look...", icon="FILEBROWSER").filepath = ""
        row.operator("npr_anatomy.save_look", text="Save Look...", icon="FILE_TICK")


CLASSES = [
    NPR_ANATOMY_UL_points,
    NPR_ANATOMY_MT_presets,
    NPR_ANATOMY_PT_main,
    NPR_ANATOMY_PT_transfer,
    NPR_ANATOMY_PT_levels,
    NPR_ANATOMY_PT_lighting,
    NPR_ANATOMY_PT_cutaway,
    NPR_ANATOMY_PT_post,
    NPR_ANATOMY_PT_render,
    NPR_ANATOMY_PT_presets,
]


def unregister_extra() -> None:
    tf_plot.forget()
