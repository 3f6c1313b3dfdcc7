# SPDX-License-Identifier: GPL-3.0-or-later
"""Cutaways: an empty the user moves cuts the volume open.

The cutter is an empty; the material reads each sample's position in the empty's own space (Texture
Coordinate > Object, with the empty as its object), so moving, rotating, scaling or keyframing the
empty moves the cut live, in Cycles and EEVEE, with no handler. ``PLANE`` cuts away the half space the
empty's +Z axis points into; ``BOX`` cuts away the inside of the empty's cube (its display size, times
its scale). ``CONTEXT`` cuts the levels after the first and keeps the focus whole (the classic
cutaway); ``ALL`` cuts every level (a slab or section).

The cut multiplies the extinction, before the shared ``NPR Extinction`` node, by
``keep`` (ALL) or ``1 - (1 - focus) (1 - keep)`` (CONTEXT, focus = the first level's membership), so
the beauty, the auxiliary images of the image-space stack and the EXR layer variants, which all start
from that extinction, are cut alike. The edge is a smoothstep half a voxel wide on either side.
"""

from __future__ import annotations

from typing import Any

import bpy

from .build import TreeBuilder, add_driver, set_socket
from .schema import LookError

CUTTER = "NPR Cutter"  # the Texture Coordinate node whose object is the cutter
BOX_SIZE = "NPR Cutter Size"  # value node: the empty's display size (driven)
EDGE = "NPR Cut Edge"  # value node: half the width of the cut's soft edge, in the cutter's units


def key(cutaway: Any) -> str:
    """What decides the node structure ("" when off): a change rebuilds the material."""
    return f"{cutaway.shape}:{cutaway.cuts}" if cutaway.enabled else ""


def cutter(cutaway: Any) -> Any:
    """The cutter empty a cutaway names (None when off); LookError when it is missing."""
    if not cutaway.enabled:
        return None
    obj = bpy.data.objects.get(cutaway.cutter) if cutaway.cutter else None
    if obj is None:
        raise LookError(
            f"cutaway.cutter: no object named {cutaway.cutter!r} in this file (add one with the "
            "panel's Add Cutter, or name an empty)"
        )
    return obj


def build_cut(b: TreeBuilder, cutaway: Any, weights: list) -> Any:
    """The factor (1 kept, 0 cut) the extinction is multiplied by."""
    tc = b.node("ShaderNodeTexCoord", CUTTER)
    p = tc.outputs["Object"]
    edge = b.value(0.001, EDGE)
    if cutaway.shape == "PLANE":
        z = b.node("ShaderNodeSeparateXYZ")
        b.feed(z.inputs[0], p)
        inside = z.outputs["Z"]
        size = 0.0
    else:
        a = b.node("ShaderNodeSeparateXYZ")
        b.feed(a.inputs[0], b.vmath("ABSOLUTE", p))
        inside = b.math("MAXIMUM", b.math("MAXIMUM", a.outputs["X"], a.outputs["Y"]), a.outputs["Z"])
        size = b.value(1.0, BOX_SIZE)
    # keep = 1 outside (below the plane, or beyond the box), 0 inside, a smoothstep across the edge
    ramp = b.node("ShaderNodeMapRange", "NPR Cut Keep", interpolation_type="SMOOTHSTEP", clamp=True)
    b.feed(ramp.inputs["Value"], inside)
    b.feed(ramp.inputs["From Min"], b.math("SUBTRACT", size, edge))
    b.feed(ramp.inputs["From Max"], b.math("ADD", size, edge))
    if cutaway.shape == "PLANE":
        b.feed(ramp.inputs["To Min"], 1.0)
        b.feed(ramp.inputs["To Max"], 0.0)
    keep = ramp.outputs["Result"]
    if cutaway.cuts == "ALL" or not weights:
        return keep if cutaway.cuts == "ALL" else 1.0
    return b.math(
        "SUBTRACT",
        1.0,
        b.math("MULTIPLY", b.math("SUBTRACT", 1.0, weights[0]), b.math("SUBTRACT", 1.0, keep)),
        name="NPR Cut",
    )


def apply_cutaway(tree: bpy.types.NodeTree, cutaway: Any, voxel_size: float) -> None:
    """Point the cut at its cutter (and its box size), set the soft edge to half a voxel."""
    obj = cutter(cutaway)
    tc = tree.nodes.get(CUTTER)
    if obj is None or tc is None:
        return
    if tc.object != obj:
        tc.object = obj
    scale = max(1e-9, max(abs(s) for s in obj.matrix_world.to_scale()))
    set_socket(tree.nodes[EDGE].outputs[0], 0.5 * float(voxel_size) / scale)
    size = tree.nodes.get(BOX_SIZE)
    if size is not None and obj.type == "EMPTY" and size.get("npr_cutter") != obj.name:
        add_driver(size.outputs[0], "OBJECT", obj, "empty_display_size")
        size["npr_cutter"] = obj.name
