# SPDX-License-Identifier: GPL-3.0-or-later
"""The transfer function as a widget the user drags: the material's own colour ramp, drawn with
Blender's ``template_color_ramp``, kept in step with the look both ways.

Look -> widget: the material's ramp holds exactly the control points the look draws (every look change
sets them). Widget -> look: after the user drags, recolours, adds or removes an element, Blender
updates the material; a ``depsgraph_update_post`` handler sees that the ramp no longer holds what the
look draws and maps the edit back onto the peaks and extra points (``tf_edit.ramp_edit``), writes them
into the panel's properties and applies the look (the ramp then holds the look's points again). Undo
restores both, as both are Blender data. The handler returns at once when no scan material changed.
"""

from __future__ import annotations

from typing import Any

import bpy
from bpy.app.handlers import persistent

from ..look import transfer_edit as tf_edit
from ..scene import scan_object
from ..siblings import handle, schema
from . import props

_seen: dict = {}  # material name -> the ramp elements last seen (what the look drew)


def ramp_elements(obj: bpy.types.Object) -> list:
    ramp = handle.NprMaterial(obj.data.materials[0]).transfer_function
    return [(float(e.position), tuple(float(c) for c in e.color)) for e in ramp.elements]


def sync(obj: bpy.types.Object) -> bool:
    """If the ramp of ``obj``'s material was edited, write the edit into the look; True if it was."""
    elements = ramp_elements(obj)
    key = obj.data.materials[0].name
    if _seen.get(key) == elements:
        return False
    look = props.read_look(obj, validate=False)
    try:
        new = tf_edit.ramp_edit(look, scan_object.scan_meta(obj), elements)
    except (ValueError, props.LookError):
        new = None
    if new is not None:
        with props.suspended():
            schema.write_settings(getattr(obj, props.ROOT).look.transfer_function, new)
        try:  # a ramp edit changes the transfer function only (not shift, stretch or the thresholds)
            look.transfer_function = new.validate()
            props.apply(obj, {"tf"}, look=look)
        except props.LookError:
            props.apply(obj, {"tf"})  # reports what is wrong in the panel
        elements = ramp_elements(obj)
    _seen[key] = elements
    return new is not None


@persistent
def _on_depsgraph(scene: bpy.types.Scene, depsgraph: Any = None) -> None:
    if depsgraph is None or not depsgraph.id_type_updated("MATERIAL"):
        return
    for obj in scene.objects:
        if (
            obj.type == "VOLUME"
            and obj.data.materials
            and getattr(obj, props.ROOT).initialized
            and scan_object.is_scan(obj)
        ):
            try:
                sync(obj)
            except (KeyError, AttributeError, ReferenceError, ValueError, props.NprAnatomyError) as exc:
                # a material that is not (or no longer) an NPR material: the widget has nothing to sync;
                # said once per material, not on every update
                key = obj.data.materials[0].name if obj.data.materials else obj.name
                if _seen.get(key) != "failed":
                    print(
                        f"npr_anatomy: the transfer function widget of {obj.name} cannot follow its material "
                        f"({exc.__class__.__name__}: {exc})"
                    )
                _seen[key] = "failed"


def draw(layout: bpy.types.UILayout, obj: bpy.types.Object) -> None:
    """The ramp widget, and its axis in the scan's units (the peaks' boxes give their centres)."""
    mat = obj.data.materials[0] if obj.data.materials else None
    if mat is None or mat.node_tree is None or handle.TRANSFER_FUNCTION not in mat.node_tree.nodes:
        return
    layout.template_color_ramp(handle.NprMaterial(mat).transfer_function_node, "color_ramp", expand=True)
    info = scan_object.scan_info(obj)
    unit = info.unit or "units"
    layout.label(
        text=f"Left end = {info.to_units(0.0):.0f} {unit}, right end = {info.to_units(1.0):.0f} {unit}; drag the points"
    )


CLASSES: list = []


def register_extra() -> None:
    bpy.app.handlers.depsgraph_update_post.append(_on_depsgraph)


def unregister_extra() -> None:
    if _on_depsgraph in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(_on_depsgraph)
    _seen.clear()
