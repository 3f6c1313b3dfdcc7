# SPDX-License-Identifier: GPL-3.0-or-later
"""Default scan material: emission-absorption direct volume rendering through a transfer function.

    density grid -> ColorRamp (transfer function: colour + alpha = opacity)
                 -> extinction = opacity * opacity_scale / scale     (1/mm -> 1/Blender unit)
                 -> Emission(colour, extinction) + Volume Absorption(black, extinction)

Along a ray the emitted and absorbed amounts match, so an opaque region shows exactly its colour
(with view transform Standard), and because extinction is per millimetre the look does not change
with the voxel size, the step size or the Blender scale.
"""

from __future__ import annotations

from typing import Any

import bpy

from .build import material_tree

# Names of the nodes other code reads or updates (panel, tests).
DVR_NODE_NAMES = {
    "density": "NPR Density",
    "tf": "NPR Transfer Function",
    "extinction": "NPR Extinction",
    "scale": "NPR Opacity Scale",
}


def _clear(tree):
    for node in list(tree.nodes):
        tree.nodes.remove(node)


def build_dvr_material(
    name: str, points: list, opacity_scale: float, scale: float, material: bpy.types.Material | None = None
) -> bpy.types.Material:
    """Create (or rebuild in place) the DVR material.

    ``points``: iterable of objects with ``density``, ``color`` (r, g, b) and ``opacity`` (the
    transfer function's control points, sorted); ``opacity_scale``: extinction per mm at opacity 1;
    ``scale``: Blender units per millimetre of the scan.
    """
    mat = material or bpy.data.materials.new(name)
    tree = material_tree(mat)
    _clear(tree)
    nodes: Any = tree.nodes  # Any: each node's properties depend on the type name it is made from
    links = tree.links

    ramp, ext = _density_to_extinction(nodes, links)
    _emission_and_absorption(nodes, links, ramp, ext)
    update_dvr_material(mat, points, opacity_scale, scale)
    return mat


def _density_to_extinction(nodes: Any, links: Any) -> tuple:
    """The density attribute through the transfer function's ramp, its alpha times the opacity scale:
    (the ramp, the extinction node)."""
    attr = nodes.new("ShaderNodeAttribute")
    attr.name = attr.label = DVR_NODE_NAMES["density"]
    attr.attribute_type = "GEOMETRY"
    attr.attribute_name = "density"
    attr.location = (-900, 0)

    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.name = ramp.label = DVR_NODE_NAMES["tf"]
    ramp.location = (-650, 0)
    links.new(attr.outputs["Factor"], ramp.inputs["Fac"])

    k = nodes.new("ShaderNodeValue")
    k.name = k.label = DVR_NODE_NAMES["scale"]
    k.location = (-650, -300)

    ext = nodes.new("ShaderNodeMath")
    ext.operation = "MULTIPLY"
    ext.name = ext.label = DVR_NODE_NAMES["extinction"]
    ext.location = (-350, -150)
    links.new(ramp.outputs["Alpha"], ext.inputs[0])
    links.new(k.outputs[0], ext.inputs[1])
    return ramp, ext


def _emission_and_absorption(nodes: Any, links: Any, ramp: Any, ext: Any) -> None:
    """Emission of the ramp's colour and grey absorption, both at the extinction, into the output."""
    emit = nodes.new("ShaderNodeEmission")
    emit.location = (-150, 100)
    links.new(ramp.outputs["Color"], emit.inputs["Color"])
    links.new(ext.outputs[0], emit.inputs["Strength"])

    absorb = nodes.new("ShaderNodeVolumeAbsorption")
    absorb.location = (-150, -150)
    absorb.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)  # absorbs all wavelengths alike
    links.new(ext.outputs[0], absorb.inputs["Density"])

    add = nodes.new("ShaderNodeAddShader")
    add.location = (80, 0)
    links.new(emit.outputs[0], add.inputs[0])
    links.new(absorb.outputs[0], add.inputs[1])

    out = nodes.new("ShaderNodeOutputMaterial")
    out.location = (300, 0)
    links.new(add.outputs[0], out.inputs["Volume"])


def set_transfer_function(ramp: bpy.types.ColorRamp, points: list) -> None:
    """Make a ColorRamp hold exactly the transfer function's control points (colour + alpha = opacity)."""
    ramp.interpolation = "LINEAR"
    ramp.color_mode = "RGB"
    points = list(points)
    if len(points) > 32:
        raise ValueError(f"a transfer function holds at most 32 points, got {len(points)}")
    elements = ramp.elements
    current = [(e.position, tuple(e.color)) for e in elements]
    wanted = [(float(p.density), (*map(float, p.color), float(p.opacity))) for p in points]
    if len(current) == len(wanted) and all(
        abs(a[0] - b[0]) < 1e-7 and all(abs(x - y) < 1e-7 for x, y in zip(a[1], b[1])) for a, b in zip(current, wanted)
    ):
        return
    if len(current) == len(wanted):
        # Same count (a slider drag): all positions and colours in one go, without an update per value
        # (an RNA update each re-tags the material); then one update of the tree.
        elements.foreach_set("position", [w[0] for w in wanted])
        elements.foreach_set("color", [c for w in wanted for c in w[1]])
        if ramp.id_data is not None:  # the node tree holding the ramp (always: bpy's types allow None)
            ramp.id_data.update_tag()
        if all(abs(e.position - w[0]) < 1e-6 for e, w in zip(elements, wanted)):
            return
    while len(elements) > 1:
        elements.remove(elements[-1])
    elements[0].position, elements[0].color = wanted[0]
    for pos, color in wanted[1:]:
        elements.new(pos).color = color


def update_dvr_material(mat: bpy.types.Material, points: list, opacity_scale: float, scale: float) -> None:
    """Change the transfer function and opacity scale in place (node values only)."""
    nodes: Any = material_tree(mat).nodes  # as in build_dvr_material
    set_transfer_function(nodes[DVR_NODE_NAMES["tf"]].color_ramp, points)
    nodes[DVR_NODE_NAMES["scale"]].outputs[0].default_value = float(opacity_scale) / float(scale)
