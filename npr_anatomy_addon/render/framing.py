# SPDX-License-Identifier: GPL-3.0-or-later
"""An illustration's camera framed on what its look shows: the visible voxels centred, filling the
camera's ``fill`` of the frame's smaller side, with the label columns' room left free beside them."""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np

from ..io import label_maps
from ..look.placement import placed
from ..outputs import leaders
from ..scene import camera as camera_mod
from ..scene.scan_object import grid_path, scan_info
from ..volume import visible

MAX_COLUMN = 0.25  # the most of the frame's width one label column may keep free


def visible_world_points(obj: bpy.types.Object, look: Any) -> np.ndarray:
    """World-space points of the voxels ``look`` shows on the scan object (empty without its grid file)."""
    meta = scan_info(obj).meta
    pts = visible.visible_points(grid_path(obj), meta, placed(look, meta, obj.name))
    m = np.array(obj.matrix_world)
    return pts @ m[:3, :3].T + m[:3, 3]


def label_texts(look: Any, meta: dict, labels: Any) -> list:
    """The texts the labels may write: the density levels' names and the label levels' labels' names."""
    names = {int(k): v for k, v in (meta.get("labels") or {}).get("names", {}).items()}
    out = []
    for lv in look.levels:
        out += [names[i] for i in sorted(label_maps.select(names, lv.labels))] if lv.labels else [lv.name]
    texts = {it.name: it.text for it in labels.items if it.text}
    return [texts.get(t, t) for t in out if all(it.name != t or it.show for it in labels.items)]


def label_reserve(ill: Any, meta: dict, width: float) -> tuple:
    """(left, right) shares of the frame's width the label columns keep free ((0, 0) without labels)."""
    labels = ill.output.labels
    if not labels.enabled:
        return (0.0, 0.0)
    room = leaders.column_room(label_texts(ill.look, meta, labels), labels.font_size * ill.output.dpi / 72.0)
    share = min(MAX_COLUMN, room / max(1.0, width))
    return (0.0 if labels.side == "RIGHT" else share, 0.0 if labels.side == "LEFT" else share)


def frame_illustration(scene: bpy.types.Scene, obj: bpy.types.Object, ill: Any) -> bpy.types.Object:
    """The add-on's camera for ``ill`` (its view, orbit, zoom and fill): framed on what the look shows (the
    tissue box when it shows nothing, or with ``fill`` 0); a turntable's frames share centre and distance."""
    cam = ill.camera
    pts = visible_world_points(obj, ill.look) if cam.fill > 0 else None
    reserve = label_reserve(ill, scan_info(obj).meta, scene.render.resolution_x)
    return camera_mod.frame_camera(
        scene,
        obj,
        cam.view,
        azimuth=cam.azimuth,
        elevation=cam.elevation,
        zoom=cam.zoom,
        points=pts,
        fill=cam.fill or 0.9,
        reserve=reserve,
        orbit=bool(ill.output.turntable),
    )
