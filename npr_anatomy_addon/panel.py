# SPDX-License-Identifier: GPL-3.0-or-later
"""The sidebar (N panel, tab "NPR Anatomy") of the 3D viewport, and its operators.

Panels draw the properties of ``props.py``; the style sections are drawn from the same schema
(``look.py`` field declarations) that generated the properties, so a new style parameter appears in
the panel, the config files and the scripts at once. Operators are thin: they call plain functions
of ``props``, ``scene`` and ``config``.
"""

from __future__ import annotations

import dataclasses
import os

import bpy
import numpy as np
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import config, props, scene as scene_mod
from .errors import NprAnatomyError
from .look import (Abstraction, Contours, Hatching, ImageAbstraction, ImageEdges, LevelStyle, Lighting, Look,
                   LookError, Phong, TFPoint, Toon, TwoTone, XToon)

CATEGORY = "NPR Anatomy"
SAMPLE_CONFIGS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "sample_configs")
STYLE_PARTS = {"PHONG": ("phong", Phong), "TOON": ("toon", Toon), "TWO_TONE": ("two_tone", TwoTone),
               "HATCHING": ("hatching", Hatching), "XTOON": ("xtoon", XToon)}


def active_scan(context):
    obj = getattr(context, "active_object", None)
    return obj if props.is_scan(obj) else None


# --------------------------------------------------------------------------------------------
# Transfer-function plot: the function over the scan's histogram, as a preview image
# --------------------------------------------------------------------------------------------

PLOT_SIZE = (256, 128)
_plot_key = [None]


def plot_pixels(look: Look, histogram, size=PLOT_SIZE) -> np.ndarray:
    """RGBA float image (rows bottom to top): histogram bars (grey, square-root scale), the
    transfer function's opacity as a filled curve in its colours, level thresholds as lines."""
    w, h = size
    img = np.empty((h, w, 4), np.float32)
    img[:] = (0.13, 0.13, 0.13, 1.0)
    ys = (np.arange(h)[:, None] + 0.5) / h
    hist = np.asarray(histogram or [0.0], np.float64)
    if hist.max() > 0:
        hist = np.sqrt(hist / hist.max())
    bins = np.minimum((np.arange(w) * len(hist)) // w, len(hist) - 1)
    bars = ys <= hist[bins][None, :] * 0.95
    img[bars] = (0.32, 0.32, 0.32, 1.0)
    pts = look.transfer_function.points()
    xs = (np.arange(w) + 0.5) / w
    dens = [p.density for p in pts]
    opacity = np.interp(xs, dens, [p.opacity for p in pts])
    colour = np.stack([np.interp(xs, dens, [p.color[c] for p in pts]) for c in range(3)], axis=1)
    fill = ys <= opacity[None, :] * 0.95
    rgb = img[..., :3]
    mixed = rgb * 0.35 + colour[None, :, :] * 0.65
    rgb[fill] = mixed[fill]
    top = np.clip((opacity * 0.95 * h).astype(int), 0, h - 1)
    img[top, np.arange(w), :3] = np.minimum(colour * 1.2 + 0.15, 1.0)
    for lv in look.levels[:-1]:
        x = min(w - 1, int(lv.min_density * w))
        img[::2, x, :3] = (1.0, 1.0, 1.0)
    return img


def plot_preview(obj):
    """The preview (icon) showing ``obj``'s transfer function; redrawn only when it changed."""
    pcoll = props.previews()
    if pcoll is None:
        return None
    preview = pcoll.get("tf_plot") or pcoll.new("tf_plot")
    look = props.read_look(obj)
    meta = scene_mod.scan_meta(obj)
    key = (obj.name, repr(look.transfer_function.points()), tuple(lv.min_density for lv in look.levels),
           len(meta.get("histogram", [])))
    if _plot_key[0] != key:
        img = plot_pixels(look, meta.get("histogram"))
        preview.image_size = PLOT_SIZE
        preview.image_pixels_float.foreach_set(img.ravel())
        _plot_key[0] = key
    return preview


# --------------------------------------------------------------------------------------------
# Drawing settings from the schema
# --------------------------------------------------------------------------------------------

def draw_fields(layout, pg, cls, skip=()):
    """One row per field of dataclass ``cls`` (as declared), for its property group ``pg``."""
    col = layout.column()
    col.use_property_split = True
    col.use_property_decorate = True
    for f in dataclasses.fields(cls):
        m, name = f.metadata, f.name
        if name in skip:
            continue
        if "vector" in m and m["count"]:
            cname, _, _, shift = m["count"]
            if cname not in skip:
                col.prop(pg, cname)
                skip = (*skip, cname)
            sub = col.column(align=True)
            for i in range(getattr(pg, cname) + shift):
                sub.prop(pg, name, index=i, text=f"{props.label(name).rstrip('s')} {i + 1}")
        elif "texture" in m:
            col.template_icon_view(pg, name, show_labels=True, scale=5.0)
            if getattr(pg, name) == props.CUSTOM_TEXTURE:
                col.prop(pg, name + "_path")
        elif any(k in m for k in ("range", "colour", "flag", "choices", "vector", "text")):
            col.prop(pg, name)
    return col


def draw_level(layout, obj, level, index, count):
    meta = scene_mod.scan_meta(obj)
    unit = (meta.get("mapping") or {}).get("unit") or "scanner units"
    col = layout.column()
    col.use_property_split = True
    col.prop(level, "name")
    if index < count - 1:
        col.prop(level, "threshold_value", text=f"Threshold ({unit})")
        col.prop(level, "min_density", text="Threshold (density)", slider=True)
    else:
        col.label(text="Holds everything below the levels above", icon="INFO")

    box = layout.box()
    box.label(text="Edges", icon="MOD_EDGESPLIT")
    c = level.contours
    row = box.row()
    row.prop(c, "enabled", text="Contours")
    if c.enabled:
        draw_fields(box, c, Contours, skip=("enabled",))

    box = layout.box()
    box.label(text="Stylised shading", icon="SHADING_RENDERED")
    box.prop(level, "shading", text="")
    part = STYLE_PARTS.get(level.shading)
    if part is not None:
        draw_fields(box, getattr(level, part[0]), part[1])
    else:
        box.label(text="Unshaded: the transfer-function colour")

    box = layout.box()
    box.label(text="Abstraction", icon="MOD_SMOOTH")
    a = level.abstraction
    box.prop(a, "saturation")
    if a.saturation:
        draw_fields(box, a, Abstraction, skip=("saturation",))
    if "density_filtered" in meta.get("filtered_grids", []):
        f = meta.get("settings", {})
        box.prop(level, "filtered", text=f"3D-filtered ({f.get('filter', '').lower()} r={f.get('filter_radius', 0):g})")
    else:
        box.label(text="3D filter: re-import with a 3D filter to use one", icon="INFO")


# --------------------------------------------------------------------------------------------
# Panels
# --------------------------------------------------------------------------------------------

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


class NPR_ANATOMY_PT_main(_Panel, bpy.types.Panel):
    bl_label = "NPR Anatomy"

    def draw(self, context):
        layout = self.layout
        row = layout.row(align=True)
        row.operator("npr_anatomy.import_scan", text="Import Scan", icon="IMPORT")
        row.menu("NPR_ANATOMY_MT_add_sample", text="Add Sample", icon="VOLUME_DATA")
        obj = active_scan(context)
        if obj is None:
            layout.label(text="Select a scan object, or import a scan", icon="INFO")
            return
        if not obj.npr_anatomy.initialized:
            layout.operator("npr_anatomy.use_settings", icon="MODIFIER")
            return
        meta = scene_mod.scan_meta(obj)
        box = layout.box()
        col = box.column(align=True)
        col.label(text=obj.name, icon="VOLUME_DATA")
        col.label(text=f"File: {os.path.basename(meta.get('source', '').rstrip('/'))}")
        col.label(text="Voxels: " + " x ".join(str(s) for s in meta.get("size", [])))
        col.label(text="Spacing: " + " x ".join(f"{s:.3g}" for s in meta.get("spacing", [])) + " mm")
        m = meta.get("mapping") or {}
        unit = m.get("unit") or "units"
        col.label(text=f"Values: {meta.get('value_min', 0):.6g} .. {meta.get('value_max', 0):.6g} {unit}")
        col.label(text=f"Density 0..1 = {m.get('low', 0):.6g} .. {m.get('high', 1):.6g} {unit} ({m.get('mode', '')})")
        box.operator("npr_anatomy.reimport_scan", icon="FILE_REFRESH")
        err = props.error(obj)
        if err:
            row = layout.row()
            row.alert = True
            row.label(text=err, icon="ERROR")


class NPR_ANATOMY_UL_points(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        row = layout.row(align=True)
        row.prop(item, "density", text="")
        row.prop(item, "opacity", text="")
        row.prop(item, "color", text="")


class NPR_ANATOMY_PT_transfer(_ScanPanel, bpy.types.Panel):
    bl_label = "Transfer Function"

    def draw(self, context):
        layout = self.layout
        obj = active_scan(context)
        p = obj.npr_anatomy
        tf = p.look.transfer_function
        preview = plot_preview(obj)
        if preview is not None:
            layout.template_icon(icon_value=preview.icon_id, scale=8.0)
        meta = scene_mod.scan_meta(obj)
        m = meta.get("mapping") or {"low": 0.0, "high": 1.0}
        unit = m.get("unit") or ""
        for name in ("skin", "bone", "other"):
            peak = getattr(tf, name)
            box = layout.box()
            row = box.row()
            row.label(text=name.capitalize())
            row.prop(peak, "opacity", slider=True)
            row.prop(peak, "color", text="")
            row = box.row(align=True)
            row.prop(peak, "center", slider=True)
            row.prop(peak, "width", slider=True)
            value = m["low"] + peak.center * (m["high"] - m["low"])
            box.label(text=f"Centre = {value:.0f} {unit}".rstrip())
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

    def draw(self, context):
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

    def draw(self, context):
        layout = self.layout
        lighting = active_scan(context).npr_anatomy.look.lighting
        col = layout.column()
        col.use_property_split = True
        col.prop(lighting, "mode")
        if lighting.mode == "OBJECT":
            col.prop_search(lighting, "light", bpy.data, "objects")
        else:
            col.prop(lighting, "headlight_offset")
        draw_fields(layout, lighting, Lighting, skip=("mode", "light", "headlight_offset"))


class NPR_ANATOMY_PT_post(_ScanPanel, bpy.types.Panel):
    bl_label = "Image Effects"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        post = active_scan(context).npr_anatomy.look.post
        for title, icon, pg, cls in (("Abstraction (image space)", "MOD_SMOOTH", post.abstraction, ImageAbstraction),
                                     ("Edges (image space)", "MOD_EDGESPLIT", post.edges, ImageEdges)):
            box = layout.box()
            box.label(text=title, icon=icon)
            box.prop(pg, "method", text="")
            if pg.method != "NONE":
                skip = ("method",) if not (cls is ImageAbstraction and pg.method != "BILATERAL") else ("method", "threshold")
                if cls is ImageEdges and pg.method != "DOG":
                    skip = (*skip, "width", "width_ratio")
                draw_fields(box, pg, cls, skip=skip)
        if post.abstraction.method != "NONE" or post.edges.method != "NONE":
            layout.label(text="Shows in renders (F12, Render Illustration), not in the viewport", icon="INFO")


class NPR_ANATOMY_PT_render(_ScanPanel, bpy.types.Panel):
    bl_label = "Render"

    def draw(self, context):
        layout = self.layout
        p = active_scan(context).npr_anatomy
        col = layout.column()
        col.use_property_split = True
        col.prop(p.look.render, "engine")
        col.prop(p.look.render, "quality")
        col.separator()
        col.prop(p.camera, "view")
        col.prop(p.camera, "azimuth")
        col.prop(p.camera, "elevation")
        col.prop(p.camera, "zoom")
        col.separator()
        col.prop(p.output, "size")
        col.prop(p.output, "dpi")
        col.prop(p.output, "transparent")
        if not p.output.transparent:
            col.prop(p.output, "background_color")
        col.prop(p.output, "exr")
        col.prop(p.output, "turntable")
        if p.output.turntable:
            col.prop(p.output, "preview")
        col.prop(p, "output_path")
        layout.operator("npr_anatomy.render_illustration", icon="RENDER_STILL")


class NPR_ANATOMY_MT_presets(bpy.types.Menu):
    bl_idname = "NPR_ANATOMY_MT_presets"
    bl_label = "Shipped Looks"

    def draw(self, context):
        for path in shipped_looks():
            op = self.layout.operator("npr_anatomy.load_look", text=look_label(path))
            op.filepath = path


class NPR_ANATOMY_PT_presets(_ScanPanel, bpy.types.Panel):
    bl_label = "Presets"

    def draw(self, context):
        layout = self.layout
        layout.menu("NPR_ANATOMY_MT_presets", icon="PRESET")
        row = layout.row(align=True)
        row.operator("npr_anatomy.load_look", text="Load Look...", icon="FILEBROWSER").filepath = ""
        row.operator("npr_anatomy.save_look", text="Save Look...", icon="FILE_TICK")


def shipped_looks() -> list:
    if not os.path.isdir(SAMPLE_CONFIGS):
        return []
    return sorted(os.path.join(SAMPLE_CONFIGS, n) for n in os.listdir(SAMPLE_CONFIGS) if n.endswith(".toml"))


def look_label(path: str) -> str:
    return os.path.splitext(os.path.basename(path))[0].replace("_", " ").capitalize()


# --------------------------------------------------------------------------------------------
# Operators
# --------------------------------------------------------------------------------------------

class _ScanOperator:
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return active_scan(context) is not None


class NPR_ANATOMY_OT_use_settings(_ScanOperator, bpy.types.Operator):
    """Edit this scan with the NPR Anatomy panel (settings taken from its material)"""

    bl_idname = "npr_anatomy.use_settings"
    bl_label = "Edit with NPR Anatomy"

    def execute(self, context):
        props.ensure(active_scan(context))
        return {"FINISHED"}


class NPR_ANATOMY_OT_point_add(_ScanOperator, bpy.types.Operator):
    """Add a transfer-function control point"""

    bl_idname = "npr_anatomy.point_add"
    bl_label = "Add Point"

    def execute(self, context):
        obj = active_scan(context)
        look = props.read_look(obj)
        look.transfer_function.extra_points.append(TFPoint(0.5, (1.0, 1.0, 1.0), 0.0))
        props.store(obj, look)
        obj.npr_anatomy.active_point = len(look.transfer_function.extra_points) - 1
        return {"FINISHED"}


class NPR_ANATOMY_OT_point_remove(_ScanOperator, bpy.types.Operator):
    """Remove the selected transfer-function control point"""

    bl_idname = "npr_anatomy.point_remove"
    bl_label = "Remove Point"

    def execute(self, context):
        obj = active_scan(context)
        p = obj.npr_anatomy
        look = props.read_look(obj)
        pts = look.transfer_function.extra_points
        if not pts:
            return {"CANCELLED"}
        pts.pop(min(p.active_point, len(pts) - 1))
        props.store(obj, look)
        p.active_point = max(0, min(p.active_point, len(pts) - 1))
        return {"FINISHED"}


class NPR_ANATOMY_OT_level_add(_ScanOperator, bpy.types.Operator):
    """Split the selected level in two at the middle of its density range"""

    bl_idname = "npr_anatomy.level_add"
    bl_label = "Add Level"

    def execute(self, context):
        obj = active_scan(context)
        p = obj.npr_anatomy
        look = props.read_look(obj)
        if len(look.levels) >= 8:
            self.report({"ERROR"}, "At most 8 levels")
            return {"CANCELLED"}
        i = min(p.active_level, len(look.levels) - 1)
        top = look.levels[i - 1].min_density if i > 0 else 1.0
        new = LevelStyle(name=f"level {len(look.levels) + 1}", min_density=(look.levels[i].min_density + top) / 2)
        new.contours.gradient_gate = 0.0
        look.levels.insert(i, new)
        props.store(obj, look)
        p.active_level = i
        return {"FINISHED"}


class NPR_ANATOMY_OT_level_remove(_ScanOperator, bpy.types.Operator):
    """Remove the selected level (its densities join the level below, or above for the last)"""

    bl_idname = "npr_anatomy.level_remove"
    bl_label = "Remove Level"

    def execute(self, context):
        obj = active_scan(context)
        p = obj.npr_anatomy
        look = props.read_look(obj)
        if len(look.levels) < 2:
            self.report({"ERROR"}, "A look needs at least one level")
            return {"CANCELLED"}
        i = min(p.active_level, len(look.levels) - 1)
        look.levels.pop(i)
        look.levels[-1].min_density = 0.0
        props.store(obj, look)
        p.active_level = max(0, min(i, len(look.levels) - 1))
        return {"FINISHED"}


class NPR_ANATOMY_OT_load_look(_ScanOperator, bpy.types.Operator, ImportHelper):
    """Apply the look, camera and output of an illustration config file (.toml) to this scan"""

    bl_idname = "npr_anatomy.load_look"
    bl_label = "Load Look"

    filename_ext = ".toml"
    filter_glob: StringProperty(default="*.toml", options={"HIDDEN"})

    def invoke(self, context, event):
        if self.filepath:
            return self.execute(context)
        return ImportHelper.invoke(self, context, event)

    def execute(self, context):
        obj = active_scan(context)
        try:
            ill = config.load(bpy.path.abspath(self.filepath), need_scan=False)
        except NprAnatomyError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        props.store(obj, ill.look, ill.camera, ill.output)
        err = props.error(obj)
        if err:
            self.report({"WARNING"}, f"Look loaded, but not applied: {err}")
        else:
            self.report({"INFO"}, f"Applied look {look_label(self.filepath)}")
        return {"FINISHED"}


class NPR_ANATOMY_OT_save_look(_ScanOperator, bpy.types.Operator, ExportHelper):
    """Save this scan's look, camera and output as an illustration config file (.toml)"""

    bl_idname = "npr_anatomy.save_look"
    bl_label = "Save Look"
    bl_options = {"REGISTER"}

    filename_ext = ".toml"
    filter_glob: StringProperty(default="*.toml", options={"HIDDEN"})

    def execute(self, context):
        obj = active_scan(context)
        path = bpy.path.abspath(self.filepath)
        try:
            config.save(props.read(obj), path)
        except (OSError, LookError) as exc:
            self.report({"ERROR"}, f"Could not save {path}: {exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Saved {path}")
        return {"FINISHED"}


_pending_renders: list = []


def _render_done(scene, *args):
    while _pending_renders:
        path, note = _pending_renders.pop()
        img = bpy.data.images.get("Render Result")
        if img is None:
            continue
        img.save_render(path, scene=scene)
        from .pngmeta import CONFIG_KEY, add_text

        add_text(path, CONFIG_KEY, note)
        print(f"NPR Anatomy: wrote {path}")
    _remove_render_handlers()


def _render_cancelled(scene, *args):
    _pending_renders.clear()
    _remove_render_handlers()


def _remove_render_handlers():
    for lst, fn in ((bpy.app.handlers.render_complete, _render_done),
                    (bpy.app.handlers.render_cancel, _render_cancelled)):
        if fn in lst:
            lst.remove(fn)


def output_file(obj, path: str) -> str:
    """The PNG a 'Render Illustration' writes: ``path`` (``//`` = beside the .blend), default name."""
    path = path or f"//{bpy.path.clean_name(obj.name)}.png"
    if path.startswith("//") and not bpy.data.filepath:
        raise NprAnatomyError(f"{path} is relative to the .blend file: save the .blend first, "
                              "or choose an absolute output path")
    path = os.path.abspath(bpy.path.abspath(path))
    if not path.lower().endswith(".png"):
        path += ".png"
    from .outputs import check_writable

    return check_writable(path)


class NPR_ANATOMY_OT_render_illustration(_ScanOperator, bpy.types.Operator):
    """Render this scan's illustration (look, camera, size, background) to the output PNG, with the
    multilayer EXR and turntable frames when the Render settings ask for them"""

    bl_idname = "npr_anatomy.render_illustration"
    bl_label = "Render Illustration"
    bl_options = {"REGISTER"}

    def execute(self, context):
        from . import outputs

        obj = active_scan(context)
        try:
            path = output_file(obj, obj.npr_anatomy.output_path)
            ill = props.read(obj)
            if bpy.app.background or context.window is None:
                written = outputs.render_outputs(context.scene, obj, ill, path)
                self.report({"INFO"}, f"Wrote {', '.join(written)}")
                return {"FINISHED"}
            scene_mod.apply_look(obj, ill.look)
            scene_mod.setup_illustration(context.scene, obj, ill)
        except (NprAnatomyError, ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        if ill.output.exr or ill.output.turntable:
            return self._start_frames(context, obj, ill, path)
        # one still: Blender's own render job (render window, progress, Esc), saved when complete
        s = context.scene.render.image_settings
        s.file_format, s.color_mode, s.color_depth = "PNG", "RGBA", "8"
        context.scene.render.use_stamp = False
        _pending_renders[:] = [(path, scene_mod.illustration_note(ill))]
        bpy.app.handlers.render_complete.append(_render_done)
        bpy.app.handlers.render_cancel.append(_render_cancelled)
        bpy.ops.render.render("INVOKE_DEFAULT")
        self.report({"INFO"}, f"Rendering to {path}")
        return {"FINISHED"}

    # several images (turntable frames, EXR layers): one per timer tick, so the UI answers between
    # them, the status bar counts, and Esc stops after the current image
    def _start_frames(self, context, obj, ill, path):
        from . import outputs

        self._obj_name, self._ill, self._path = obj.name, ill, path
        self._plan, self._done, self._written = outputs.output_plan(ill, path), 0, []
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.05, window=context.window)
        wm.progress_begin(0, len(self._plan))
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _end(self, context, text):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)
        self.report({"INFO"} if text.startswith("Wrote") else {"WARNING"}, text)

    def modal(self, context, event):
        from . import outputs

        if event.type == "ESC" and event.value == "PRESS":
            self._end(context, f"Render stopped after {self._done} of {len(self._plan)} images")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        obj = bpy.data.objects.get(self._obj_name)
        if obj is None:
            self._end(context, "The scan object was removed: render stopped")
            return {"CANCELLED"}
        frame, png, exr = self._plan[self._done]
        try:
            self._written += outputs.render_one(context.scene, obj, frame, png, exr)
            self._done += 1
            if self._done == len(self._plan) and self._ill.output.turntable and self._ill.output.preview:
                self._written.append(outputs.write_preview([p for _, p, _ in self._plan],
                                                           outputs.preview_path(self._path),
                                                           self._ill.output.background))
        except (NprAnatomyError, ValueError, OSError) as exc:
            self._end(context, f"Render failed: {exc}")
            return {"CANCELLED"}
        context.window_manager.progress_update(self._done)
        if context.workspace is not None:
            context.workspace.status_text_set(f"NPR Anatomy: rendered {self._done} of {len(self._plan)} "
                                              "images  -  Esc to stop")
        if self._done < len(self._plan):
            return {"RUNNING_MODAL"}
        self._end(context, f"Wrote {len(self._written)} files: {self._written[0]} ...")
        return {"FINISHED"}


CLASSES = [NPR_ANATOMY_UL_points, NPR_ANATOMY_MT_presets, NPR_ANATOMY_OT_use_settings, NPR_ANATOMY_OT_point_add,
           NPR_ANATOMY_OT_point_remove, NPR_ANATOMY_OT_level_add, NPR_ANATOMY_OT_level_remove,
           NPR_ANATOMY_OT_load_look, NPR_ANATOMY_OT_save_look, NPR_ANATOMY_OT_render_illustration,
           NPR_ANATOMY_PT_main, NPR_ANATOMY_PT_transfer, NPR_ANATOMY_PT_levels, NPR_ANATOMY_PT_lighting,
           NPR_ANATOMY_PT_post, NPR_ANATOMY_PT_render, NPR_ANATOMY_PT_presets]


def unregister_extra():
    _remove_render_handlers()
    _pending_renders.clear()
    _plot_key[0] = None
