# SPDX-License-Identifier: GPL-3.0-or-later
"""One level's settings as the Levels panel draws them: its name, labels, depth, colour and threshold
(or where a tissue-class placement lands on this scan), then its style stack in boxes."""

from __future__ import annotations

from typing import Any

import bpy

from ..io import tissue_classes
from ..scene.scan_object import scan_info
from ..siblings import filtered as filtered_part
from ..siblings import styles

BOXES = (
    ("Edges", "MOD_EDGESPLIT"),
    ("Stylised shading", "SHADING_RENDERED"),
    ("Abstraction", "MOD_SMOOTH"),
    ("Enhancement", "DRIVER_DISTANCE"),
)


def placed_text(spec: str, info: Any, centre: bool) -> str:
    """Where a class or value placement lands on this scan, or why it cannot."""
    try:
        d = tissue_classes.place(spec, info.meta, centre)
    except tissue_classes.PlacementError as exc:
        return f"Does not fit this scan: {exc}"
    return f"Here: density {d:.3f} = {info.to_units(d):.4g} {info.unit}".rstrip()


def _draw_threshold(layout: bpy.types.UILayout, level: Any, index: int, count: int, info: Any) -> None:
    """The level's name, labels, depth, own colour, and its threshold (or where its placement lands)."""
    col = layout.column()
    col.use_property_split = True
    col.prop(level, "name")
    if index < count - 1 and (level.labels or info.label_names):
        col.prop(level, "labels")
        if level.labels:
            col.prop(level, "density_from", slider=True)
            if info.label_colours:
                col.prop(level, "label_colour")
    if index < count - 1:
        col.prop(level, "min_depth")
    col.prop(level, "own_colour")
    if level.own_colour:
        col.prop(level, "colour")
        col.prop(level, "opacity", slider=True)
    col.prop(level, "opacity_scale", slider=True)
    if level.labels:
        return
    if index < count - 1:
        col.prop(level, "at")
        if level.at:
            col.label(text=placed_text(level.at, info, centre=False), icon="SNAP_ON")
            return
        col.prop(level, "threshold_value", text=f"Threshold ({info.unit or 'scanner units'})")
        col.prop(level, "min_density", text="Threshold (density)", slider=True)
    else:
        col.label(text="Holds everything below the levels above", icon="INFO")


def draw_level(layout: bpy.types.UILayout, obj: bpy.types.Object, level: Any, index: int, count: int) -> None:
    """A level's threshold, then its stack in boxes: edges, stylised shading, abstraction."""
    info = scan_info(obj)
    _draw_threshold(layout, level, index, count, info)
    for title, icon in BOXES:
        box = layout.box()
        box.label(text=title, icon=icon)
        if title == "Stylised shading":
            box.prop(level, "shading", text="")
            style = styles.STYLES[level.shading]
            style.draw(box, getattr(level, style.attr) if style.attr else None)
            continue
        for part in styles.PARTS:
            if part.box == title:
                part.draw(box, getattr(level, part.attr))
        if title == "Abstraction":
            filtered_part.draw(box, level, info.filtered_grids, info.settings)
