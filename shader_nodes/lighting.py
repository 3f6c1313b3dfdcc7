# SPDX-License-Identifier: GPL-3.0-or-later
"""The material's light: a headlight that follows the camera, or a light object through drivers."""

from __future__ import annotations

from typing import Any

import bpy

from .build import add_driver, driver_target, set_socket
from .schema import LookError


def light_object(lighting: Any) -> Any:
    """The light object a ``Lighting`` names (None for the headlight); LookError if it is missing."""
    light = bpy.data.objects.get(lighting.light) if lighting.mode == "OBJECT" else None
    if lighting.mode == "OBJECT" and (light is None or light.type != "LIGHT"):
        raise LookError(f"lighting.light: no light object named {lighting.light!r} in this file")
    return light


def build_light(b: Any, geo: Any, names: Any) -> Any:
    """The unit light direction per sample: headlight (a fixed direction in camera space, +Z into
    the scene, so it follows the view) or a light object (sun: its +Z axis; others: towards it)."""
    sun = b.combine(0.0, 0.0, 1.0, name=names.LIGHT_AXIS)
    pos = b.combine(0.0, 0.0, 0.0, name=names.LIGHT_POSITION)
    to_point = b.vmath("SUBTRACT", pos, geo.outputs["Position"])
    is_point = b.value(0.0, names.LIGHT_IS_POINT)
    l_obj = b.vmath("NORMALIZE", b.mix(is_point, sun, to_point, data_type="VECTOR"))
    use_obj = b.value(0.0, names.USE_LIGHT_OBJECT)
    head_cam = b.combine(0.35, -0.45, -1.0, name=names.HEADLIGHT)
    head = b.node(
        "ShaderNodeVectorTransform",
        "NPR Headlight To World",
        vector_type="VECTOR",
        convert_from="CAMERA",
        convert_to="WORLD",
    )
    b.feed(head.inputs[0], b.vmath("NORMALIZE", head_cam))
    # both are unit vectors (the camera's transform has no scale: Cycles and EEVEE drop it) and the
    # switch is 0 or 1, so the mix needs no normalising (one node less per lit sample)
    return b.mix(use_obj, head.outputs[0], l_obj, data_type="VECTOR")


def apply_lighting(handle: Any, lighting: Any) -> None:
    """Point the material's light at ``lighting`` (drivers follow a light object as it moves)."""
    light = light_object(lighting)
    set_socket(handle.use_light_object, 1.0 if light else 0.0)
    ox, oy = lighting.headlight_offset
    for i, val in enumerate((ox, oy, -1.0)):
        set_socket(handle.headlight.inputs[i], float(val))
    axis, pos = handle.light_axis, handle.light_position
    if light is None:
        for s in list(axis.inputs) + list(pos.inputs):
            s.driver_remove("default_value")
        return
    set_socket(handle.light_is_point, 0.0 if light.data.type == "SUN" else 1.0)
    for i in range(3):
        if driver_target(handle.tree, axis.inputs[i]) is not light:
            add_driver(axis.inputs[i], "OBJECT", light, f"matrix_world[2][{i}]")
            add_driver(pos.inputs[i], "OBJECT", light, f"matrix_world[3][{i}]")
