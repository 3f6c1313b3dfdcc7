# SPDX-License-Identifier: GPL-3.0-or-later
"""The N-level NPR volume material.

Material tree (shared per-sample quantities, then one node group per level, then DVR):

    density and normal grids (+ density_filtered, normal_filtered after a 3D filter: blended
    in per level by membership, for the levels that use them; ``styles.filtered``)
    n = normalize(object->world(normal))      gradient = |normal|      v = Incoming (towards the camera)
    l = headlight (v) or a light object (``lighting``)
    n.l, n.v, r.v (r = reflect(-l, n)), pixel = Window * resolution, D = X-Toon depth, far (depth cueing's)
    transfer function (ColorRamp): colour, opacity -> extinction = opacity * opacity_scale / scale
    level i colour = "NPR Level i" group(colour, n.l, n.v, r.v, gradient, pixel, D, n, level position,
                                         parameters)   (level position: density across the level's range)
    colour = levels mixed by smoothsteps of density at each level's min_density
    Emission(colour, extinction) + Volume Absorption(black, extinction)
    (with opacity parts, e.g. enhancement: each level its own Emission + Absorption of its own
    opacity, mixed by the smoothsteps, so a level's parts are evaluated for its samples only)

Each level group holds one complete style stack from the registry (``styles``): the level's
shading style, then every level part (contours, saturation variation). Every parameter is an input
socket of the group node, so editing a parameter sets a value (``update_npr_material``); switching a
level's style, or turning a part on or off, rebuilds that level's group only. Nodes other code
touches are reached through the typed handle (``handle.NprMaterial``).
"""

from __future__ import annotations

import json
import math
from typing import Any

import bpy

from . import cutaway, label_levels, level_opacity, scan_box
from . import handle as names
from .aux_layers import build_aux, needs_aux
from .build import TreeBuilder, add_driver, add_scale_driver, driver_target, material_tree, new_group, set_socket
from .dvr import set_transfer_function
from .handle import NprMaterial
from .images import load_image
from .lighting import apply_lighting, light_object
from .sample_quantities import density_and_normal, level_position, position_name, sample_quantities, volume_shader
from .styles import COMMON_INPUTS, PARTS, contours, filtered

GROUP_PARTS = tuple(p for p in PARTS if p.build is not None)  # pure opacity parts act outside the group

CUT_KEY = "npr_cutaway"  # the cutaway's structure the tree was built for
# what the shared quantities mean (a level group built for other ones would draw wrongly beside them):
# 2 = the scan's scale as a number per render, the pixel-width contours' quantities without division;
# 3 = the extinction kept within the scan's voxel centres (``scan_box``)
VERSION_KEY, VERSION = "npr_material_version", 3

# --------------------------------------------------------------------------------------------
# Level groups
# --------------------------------------------------------------------------------------------


def level_structure(level: Any) -> str:
    """What a level group's nodes depend on: its style and which level parts are on (parts that
    are off are left out of the group: no cost per sample). Everything else is a socket value."""
    return "|".join(
        [level.shading + level.style.structure_key(level.style_settings)]
        + [p.structure(getattr(level, p.attr)) for p in GROUP_PARTS]
    )


def level_values(level: Any) -> dict:
    """Socket name -> value for a level group node, from a ``LevelStyle``."""
    vals = {}
    for part in GROUP_PARTS:
        vals.update(part.socket_values(getattr(level, part.attr)))
    vals.update(level.style.values(level.style_settings))
    return vals


def level_inputs(level: Any) -> list:
    return COMMON_INPUTS + [s for p in GROUP_PARTS for s in p.sockets()] + level.style.sockets()


def build_level_group(name: str, level: Any) -> bpy.types.NodeTree:
    """Node group of one level's style stack: shading -> each level part in turn. Outputs: the colour,
    and "Line", the contour's weight (what the line art traces; only read by its render variant)."""
    tree, gi, go = new_group(name, level_inputs(level), [("Color", "NodeSocketColor"), ("Line", "NodeSocketFloat")])
    tree[names.STYLE_KEY] = level_structure(level)
    b = TreeBuilder(tree)
    col = level.style.build(b, gi, level.style_settings)
    for part in GROUP_PARTS:
        b.column()
        settings = getattr(level, part.attr)
        if part.build is not None and part.active(settings):  # (GROUP_PARTS: all have one)
            col = part.build(b, gi, col, settings)
    b.feed(go.inputs["Color"], col)
    line = tree.nodes.get(contours.LINE)
    # the contour's weight, for the line art's render of the lines (0 without contours)
    b.feed(go.inputs["Line"], line.outputs[0] if line is not None else 0.0)
    return tree


def _group_for(mat, level):
    grp = build_level_group(f"{mat.name} · {level.name} ({level.shading})", level)
    grp["npr_material"] = mat.name
    return grp


# --------------------------------------------------------------------------------------------
# Material
# --------------------------------------------------------------------------------------------


def _empty_tree(mat: bpy.types.Material) -> bpy.types.ShaderNodeTree:
    tree = material_tree(mat)
    for node in list(tree.nodes):
        tree.nodes.remove(node)
    return tree


def _level_nodes(b, mat, look, ramp, quantities, density) -> list:
    """A group node per level (its style stack) fed the shared quantities; their colour outputs."""
    colours = []
    for i, level in enumerate(look.levels):
        node = b.node("ShaderNodeGroup", names.level_name(i))
        node.node_tree = _group_for(mat, level)
        b.feed(node.inputs["Color"], level_opacity.colour_input(b, level, i, ramp.outputs["Color"]))
        for sock, val in quantities.items():
            b.feed(node.inputs[sock], val)
        b.feed(node.inputs["Level Position"], level_position(b, density, i))
        colours.append(node.outputs["Color"])
    return colours


def _record_structure(tree, look, meta) -> None:
    """What the tree was built for (auxiliary images, cutaway, labels, opacity parts, version): an edit
    that changes any of it rebuilds the material (``update_npr_material``)."""
    tree[names.AUX_KEY] = int(needs_aux(look))
    tree[CUT_KEY] = cutaway.key(look.cutaway)
    tree[label_levels.KEY] = label_levels.key(look, meta)
    tree[level_opacity.KEY] = level_opacity.key(look)
    tree[VERSION_KEY] = VERSION


def _add_scene_drivers(tree, scene) -> None:
    """The render resolution and, for contours of a width in pixels, one pixel's width at view depth z
    (a z + c: perspective a, orthographic c), driven by the scene and its camera."""
    for i, axis in enumerate("xy"):
        add_driver(
            tree.nodes[names.RESOLUTION].inputs[i],
            "SCENE",
            scene,
            f"render.resolution_{axis}",
            expression="a * p / 100",
            extra=(("p", "render.resolution_percentage"),),
        )
    size = tree.nodes.get(contours.PIXEL_SIZE)
    if size is not None:
        extra = (
            ("t", "camera.data.type"),
            ("o", "camera.data.ortho_scale"),
            ("x", "render.resolution_x"),
            ("y", "render.resolution_y"),
            ("p", "render.resolution_percentage"),
        )
        pixels = "(max(x, y) * p / 100)"
        add_driver(
            size.inputs[0],
            "SCENE",
            scene,
            "camera.data.angle",
            expression=f"2 * tan(a / 2) / {pixels} if t == 0 else 0",
            extra=extra,
        )
        add_driver(
            size.inputs[1],
            "SCENE",
            scene,
            "camera.data.angle",
            expression=f"o / {pixels} if t == 1 else 0",
            extra=extra,
        )


def build_npr_material(
    name: str, look: Any, meta: dict, scene: bpy.types.Scene | None = None, material: bpy.types.Material | None = None
) -> bpy.types.Material:
    """Create (or rebuild in place) the NPR material of a scan from a look and import metadata."""
    mat = material or bpy.data.materials.new(name)
    bound = bound_object(mat)
    tree = _empty_tree(mat)
    old_groups = [g for g in bpy.data.node_groups if g.get("npr_material") == mat.name]
    b = TreeBuilder(tree)
    chan = label_levels.Channels(b)
    weights, density, normal_obj, gradient = density_and_normal(b, look, meta, chan)
    b.column()
    quantities, n = sample_quantities(b, normal_obj, gradient, meta, chan)
    b.column()
    ramp = b.node("ShaderNodeValToRGB", names.TRANSFER_FUNCTION)
    b.feed(ramp.inputs["Fac"], density)
    base, own = level_opacity.build(b, look, weights, ramp.outputs["Alpha"], quantities)
    keep, seen, ext = _extinction(b, look, meta, weights, base, own, chan)
    b.column()
    colours = _level_nodes(b, mat, look, ramp, quantities, density)
    b.column()
    final, ext, visible = _skipping_transparent(b, colours, weights, base, own, keep, seen, ext)
    if needs_aux(look):
        final = build_aux(b, final, ext, weights, quantities["Depth"], n, visible)
    b.feed(b.node("ShaderNodeOutputMaterial").inputs["Volume"], final)
    _record_structure(tree, look, meta)
    for g in old_groups:
        if g.users == 0:
            bpy.data.node_groups.remove(g)
    _add_scene_drivers(tree, scene or bpy.context.scene)
    if bound is not None:
        bind_object(mat, bound)
    update_npr_material(mat, look, meta)
    return mat


def _times(b: TreeBuilder, x: Any, f: Any) -> Any:
    """``x`` times the factor ``f`` (a socket), or ``x`` itself when the factor is the constant 1.0."""
    return x if isinstance(f, float) else b.math("MULTIPLY", x, f)


def _extinction(b: TreeBuilder, look: Any, meta: dict, weights: Any, base: Any, own: Any, chan: Any) -> tuple:
    """(keep, the opacity seen, the extinction): hidden labels and ghosting (``keep``), then the cutaway
    (before the extinction: beauty, aux images and EXR layers all cut), as factors of the opacity (1.0
    when there are none)."""
    keep = label_levels.clear(b, look, meta, weights, 1.0, chan)
    factor = _times(b, scan_box.build_in_box(b), keep)  # the box's faces a clean cut (no density ramp)
    if look.cutaway.enabled:
        factor = b.math("MULTIPLY", factor, cutaway.build_cut(b, look.cutaway, weights))
    seen = _times(b, base, keep)
    scale = b.value(1.0, names.OPACITY_SCALE)
    # one opacity for every level: one extinction, which emission and absorption share; with the
    # levels' own (opacity parts), the extinction is the factor of each level's own opacity
    ext = b.math("MULTIPLY", _times(b, base, factor) if own is None else factor, scale, name=names.EXTINCTION)
    return keep, seen, ext


def _skipping_transparent(
    b: TreeBuilder, colours: list, weights: Any, base: Any, own: Any, keep: Any, seen: Any, ext: Any
) -> tuple:
    """(the volume shader behind a gate that skips transparent samples, the auxiliary images' extinction,
    the visibility): transparent samples (air, clear soft tissue) skip the style stacks, since Cycles does
    not evaluate the nodes behind a closure whose mix weight is 0. Same image, far fewer node evaluations."""
    if own is None:
        shader = volume_shader(b, colours, weights, [ext] * len(colours))
    else:  # ... and each level's opacity parts too, behind its own closure (measured: docs/benchmarks.md, Cost)
        shader = volume_shader(
            b, colours, weights, [b.math("MULTIPLY", a, ext) for a in own], [_times(b, a, keep) for a in own]
        )
        ext = b.math("MULTIPLY", base, ext)  # the auxiliary images' (the opacity before the parts)
    visible = b.math("GREATER_THAN", seen, 0.01, name="NPR Visible")
    gate = b.node("ShaderNodeMixShader", "NPR Skip Transparent")
    b.feed(gate.inputs["Fac"], visible)
    b.feed(gate.inputs[2], shader)
    return gate.outputs[0], ext, visible


def bound_object(mat: bpy.types.Material) -> Any:
    """The object whose scale the material's scan scale follows (None: not bound, or not built yet)."""
    tree = mat.node_tree
    node = tree.nodes.get(names.SCAN_SCALE) if tree is not None else None
    return driver_target(tree, node.outputs[0]) if tree is not None and node is not None else None


def bind_object(mat: bpy.types.Material, obj: bpy.types.Object) -> None:
    """Drive the material's scan scale by ``obj``'s world scale (``_scan_scale``): once the object
    exists, and kept across rebuilds. One object per material: a linked duplicate of the scan at
    another scale (sharing the volume and its material) spans its depth cueing and sizes its
    pixel-width lines by the first object's scale."""
    tree = material_tree(mat)
    node = tree.nodes.get(names.SCAN_SCALE)
    if node is not None and driver_target(tree, node.outputs[0]) is not obj:
        add_scale_driver(node.outputs[0], obj)


def _check_resources(look, parts, everything):
    """Fail before changing anything: the light object and every image the styles name."""
    if everything or "lighting" in parts:
        light_object(look.lighting)
    if everything or "cutaway" in parts:
        cutaway.cutter(look.cutaway)
    for i, level in enumerate(look.levels):
        if level.style.images and (everything or ("level", i) in parts):
            for ref in level.style.images(level.style_settings).values():
                load_image(ref, level.style.image_what, level.style.square_images)


def _apply_scan_geometry(h, meta):
    lo, hi = meta.get("tissue_bounds") or meta["bounds"]
    for i, v in enumerate((a + c) / 2 for a, c in zip(lo, hi)):
        set_socket(h.scan_centre.inputs[i], v)
    set_socket(h.scan_radius.inputs[0], math.dist(lo, hi) / 2)
    scan_box.apply_scan_box(h.tree, meta)


def _apply_weights(h, look):
    label_levels.apply(h.tree, look)  # the thresholds (label levels': density gates), ghosting
    for i in range(len(look.levels)):
        pos = h.tree.nodes.get(position_name(i))
        if pos is not None:
            rlo, rhi = filtered.level_range(look.levels, i)
            span = max(rhi - rlo, 1e-4)
            set_socket(pos.inputs[1], 1.0 / span)
            set_socket(pos.inputs[2], -rlo / span)
        lo, hi = h.filtered_range(i)
        if lo is not None:
            rlo, rhi = filtered.level_range(look.levels, i)
            set_socket(lo.outputs[0], rlo)
            set_socket(hi.outputs[0], rhi)


def _apply_level(h, mat, i, level) -> bool:
    """Level ``i``'s values (its group rebuilt first if its structure changed); True if rebuilt."""
    node = h.level(i)
    rebuilt = node.node_tree.get(names.STYLE_KEY) != level_structure(level)
    if rebuilt:
        node = _replace_group_node(h.tree, node, _group_for(mat, level))
    for name, value in level_values(level).items():
        set_socket(node.inputs[name], value)
    use = h.filtered_use(i)
    if use is not None:
        set_socket(use.outputs[0], 1.0 if level.filtered else 0.0)
    level_opacity.apply_level(h.tree, i, level)
    if level.style.images:
        for node_name, ref in level.style.images(level.style_settings).items():
            tex = node.node_tree.nodes[node_name]
            img = load_image(ref, level.style.image_what, level.style.square_images)
            if tex.image != img:
                tex.image = img
    return rebuilt


def update_npr_material(mat: bpy.types.Material, look: Any, meta: dict, parts: set | None = None) -> bpy.types.Material:
    """Apply ``look`` to a material built by :func:`build_npr_material`.

    Parameter changes set node values only; a level whose style or parts changed gets its group
    rebuilt (only that one); a different number of levels rebuilds the material.
    ``parts`` limits the work to what an edit touched (the panel knows): a set of "tf" (transfer
    function), "weights" (level thresholds and blend), "lighting", "cutaway" and ``("level", i)``; None = all,
    and records the look on the material.
    """
    h = NprMaterial(mat)
    everything = parts is None
    parts = parts or set()
    _check_resources(look, parts, everything)
    if (
        h.level_count != len(look.levels)
        or h.has_aux != needs_aux(look)
        or h.tree.get(VERSION_KEY, 1) != VERSION
        or h.tree.get(CUT_KEY, "") != cutaway.key(look.cutaway)
        or h.tree.get(label_levels.KEY, "") != label_levels.key(look, meta)
        or h.tree.get(level_opacity.KEY, "") != level_opacity.key(look)
    ):
        return build_npr_material(mat.name, look, meta, material=mat)
    if everything or "tf" in parts:
        tf = look.transfer_function
        set_transfer_function(h.transfer_function, tf.points())
        set_socket(h.opacity_scale, float(tf.opacity_scale) / float(meta["scale"]))
    if everything:
        _apply_scan_geometry(h, meta)
    if everything or "weights" in parts:
        _apply_weights(h, look)
    rebuilt = False
    for i, level in enumerate(look.levels):
        if everything or ("level", i) in parts:
            rebuilt = _apply_level(h, mat, i, level) or rebuilt
    if everything or "lighting" in parts:
        apply_lighting(h, look.lighting)
    if everything or "cutaway" in parts:
        cutaway.apply_cutaway(h.tree, look.cutaway, float(meta["voxel_size"]))
    if everything:
        mat[names.LOOK_KEY] = json.dumps(look.full_dict())  # read back by Look.from_dict (props.ensure)
    if rebuilt:
        h.tree.update_tag()  # a swapped group is not seen by the depsgraph otherwise
    return mat


def _replace_group_node(tree, node, group):
    """A new group node for ``group`` in place of ``node``, with the same links.

    (Swapping ``node.node_tree`` leaves the node's sockets to be re-synced later, which drops the
    values set right after; a fresh node has its sockets at once.)
    """
    incoming = [(lk.to_socket.name, lk.from_socket) for lk in tree.links if lk.to_node == node]
    outgoing = [(lk.from_socket.name, lk.to_socket) for lk in tree.links if lk.from_node == node]
    name, location, old = node.name, tuple(node.location), node.node_tree
    tree.nodes.remove(node)
    new = tree.nodes.new("ShaderNodeGroup")
    new.node_tree = group
    new.name = new.label = name
    new.location = location
    for sock, src in incoming:
        tree.links.new(src, new.inputs[sock])
    for sock, dst in outgoing:
        tree.links.new(new.outputs[sock], dst)
    if old is not None and old.users == 0:
        bpy.data.node_groups.remove(old)
    return new
