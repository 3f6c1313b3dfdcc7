# SPDX-License-Identifier: GPL-3.0-or-later
"""The two-level (N-level) NPR volume material.

Material tree (shared per-sample quantities, then one node group per level, then DVR):

    density, normal, gradient grids (+ density_filtered, normal_filtered after a 3D filter: blended
    in per level by membership, for the levels that use them)
    n = normalize(object->world(normal))      v = Incoming (towards the camera)
    l = headlight (v) or a light object (sun: its +Z axis; point/spot/area: towards its position)
    n.l, n.v, r.v (r = reflect(-l, n)), pixel = Window * resolution, D = X-Toon depth
    transfer function (ColorRamp): colour, opacity -> extinction = opacity * opacity_scale / scale
    level i colour = "NPR Level i" group(colour, n.l, n.v, r.v, gradient, pixel, D, parameters)
    colour = levels mixed by smoothsteps of density at each level's min_density
    Emission(colour, extinction) + Volume Absorption(black, extinction)

Each level group holds one complete style stack: stylised shading (NONE/PHONG/TOON/TWO_TONE/
HATCHING/XTOON) -> contours -> saturation variation. Every parameter is an input socket of the group
node, so editing a parameter sets a value (``update_npr_material``); switching a level's shading
rebuilds that level's group only.
"""

from __future__ import annotations

import json
import math
import os

import bpy

from .build import TreeBuilder, new_group
from .dvr import set_transfer_function

TEXTURE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "textures")
LOOK_KEY = "npr_anatomy_look"
STYLE_KEY = "npr_anatomy_style"

F, C, V = "NodeSocketFloat", "NodeSocketColor", "NodeSocketVector"

COMMON_INPUTS = [
    ("Color", C, (1.0, 1.0, 1.0)), ("NdotL", F, 0.0), ("NdotV", F, 1.0), ("RdotV", F, 0.0),
    ("Gradient", F, 0.0), ("Pixel", V, (0.0, 0.0, 0.0)), ("Depth", F, 0.5),
    ("Contour Threshold", F, 0.3), ("Contour Color", C, (0.0, 0.0, 0.0)), ("Contour Strength", F, 0.0),
    ("Contour Gate", F, 0.1), ("Saturation Scale", F, 1.0),
]
STYLE_INPUTS = {
    "NONE": [],
    "PHONG": [("Ambient", F, 0.3), ("Diffuse", F, 0.7), ("Specular", F, 0.3), ("Shininess", F, 20.0)],
    "TOON": [(f"Threshold {i}", F, 2.0) for i in range(1, 5)] + [(f"Tone {i}", F, 1.0) for i in range(5)],
    "TWO_TONE": [("Cool", C, (0.1, 0.2, 0.8)), ("Warm", C, (1.0, 0.6, 0.2)), ("Specular", F, 0.3),
                 ("Shininess", F, 20.0)],
    "HATCHING": [("Spacing", F, 6.0), ("Angle", F, 45.0), ("Width", F, 0.3)]
    + [(f"Hatch Threshold {i}", F, -1.0) for i in range(1, 5)] + [("Ink", C, (0.0, 0.0, 0.0)), ("Hatch Strength", F, 1.0)],
    "XTOON": [("Tint", F, 0.0)],
}
XTOON_NODE = "NPR XToon Texture"
AUX_KEY = "npr_anatomy_aux_layers"
LAYER_MODE = "npr_layer_mode"        # view-layer property read by the material (see _aux_branch)
LAYER_MODES = {"BEAUTY": 0, "FOCUS_MASK": 1, "DEPTH": 2, "NORMAL": 3}


def aux_layers(look) -> bool:
    """Whether the material needs the auxiliary-image branch (the look's image-space stack uses
    a mask, depth or normal image)."""
    post = getattr(look, "post", None)
    return bool(post is not None and post.aux_modes())


def _aux_branch(b, beauty, ext, weights, depth, normal, visible):
    """Auxiliary images for the compositor, chosen per view layer by its ``npr_layer_mode``:
    0 the beauty, 1 the focus mask (white, the first level's share of the extinction), 2 depth
    (X-Toon D: 1 near, 0 far), 3 the normal in camera space (0.5 + n/2); depth and normal with 8x
    the extinction (the first surface met). The beauty's nodes are
    behind a closure weight of 0 in the auxiliary layers, so those renders skip the styles."""
    mode = b.node("ShaderNodeAttribute", "NPR Layer Mode", attribute_type="VIEW_LAYER", attribute_name=LAYER_MODE)
    m = mode.outputs["Fac"]
    cam_n = b.node("ShaderNodeVectorTransform", vector_type="VECTOR", convert_from="WORLD", convert_to="CAMERA")
    b.feed(cam_n.inputs[0], normal)
    ncol = b.vmath("MULTIPLY_ADD", cam_n.outputs[0], b.combine(0.5, 0.5, 0.5), b.combine(0.5, 0.5, 0.5))
    dcol = b.combine(depth, depth, depth)
    col = b.mix(b.math("GREATER_THAN", m, 2.5), dcol, ncol)
    col = b.mix(b.math("GREATER_THAN", m, 1.5), (1.0, 1.0, 1.0, 1.0), col)
    focus_share = weights[0] if weights else 1.0
    # depth and normal images: 8x the extinction, so they show the first surface the eye meets
    # (a translucent shell's front, not an average of front and back: sharper lines, less noise)
    share = b.mix(b.math("GREATER_THAN", m, 1.5), focus_share, 8.0, data_type="FLOAT")
    aux_ext = b.math("MULTIPLY", ext, share)
    emit = b.node("ShaderNodeEmission", "NPR Aux Emission")
    b.feed(emit.inputs["Color"], col)
    b.feed(emit.inputs["Strength"], aux_ext)
    absorb = b.node("ShaderNodeVolumeAbsorption")
    b.feed(absorb.inputs["Color"], (0.0, 0.0, 0.0))
    b.feed(absorb.inputs["Density"], aux_ext)
    add = b.node("ShaderNodeAddShader")
    b.feed(add.inputs[0], emit.outputs[0])
    b.feed(add.inputs[1], absorb.outputs[0])
    gate = b.node("ShaderNodeMixShader", "NPR Aux Skip Transparent")   # as the beauty: no closure in air
    b.feed(gate.inputs["Fac"], visible)
    b.feed(gate.inputs[2], add.outputs[0])
    pick = b.node("ShaderNodeMixShader", "NPR Layer Pick")
    b.feed(pick.inputs["Fac"], b.math("GREATER_THAN", m, 0.5))
    b.feed(pick.inputs[1], beauty)
    b.feed(pick.inputs[2], gate.outputs[0])
    return pick.outputs[0]


# --------------------------------------------------------------------------------------------
# Parameter values (the only thing a slider changes)
# --------------------------------------------------------------------------------------------

def level_structure(level) -> str:
    """What a level group's nodes depend on: its shading style and which optional stages it has.

    Parts that are off are left out of the group (no cost per sample); toggling them rebuilds the
    level's group, like a style switch. Everything else is a socket value."""
    c = level.contours
    gated = int(c.enabled and c.gradient_gate > 0)
    return f"{level.shading}|contours={int(c.enabled)}|gate={gated}|saturation={int(level.abstraction.saturation)}"


def level_values(level) -> dict:
    """Socket name -> value for a level group node, from a :class:`LevelStyle`."""
    c, a = level.contours, level.abstraction
    vals = {
        "Contour Threshold": c.threshold, "Contour Color": c.color,
        "Contour Strength": c.strength if c.enabled else 0.0, "Contour Gate": c.gradient_gate,
        "Saturation Scale": 1.0 / a.saturation_factor if a.saturation else 1.0,
    }
    s = level.shading
    if s == "PHONG":
        p = level.phong
        vals.update({"Ambient": p.ambient, "Diffuse": p.diffuse, "Specular": p.specular, "Shininess": p.shininess})
    elif s == "TOON":
        t = level.toon
        th = list(t.thresholds) + [2.0] * (4 - len(t.thresholds))
        tones = list(t.tones) + [t.tones[-1]] * (5 - len(t.tones))
        vals.update({f"Threshold {i + 1}": th[i] for i in range(4)})
        vals.update({f"Tone {i}": tones[i] for i in range(5)})
    elif s == "TWO_TONE":
        t = level.two_tone
        vals.update({"Cool": t.cool, "Warm": t.warm, "Specular": t.specular, "Shininess": t.shininess})
    elif s == "HATCHING":
        h = level.hatching
        th = list(h.thresholds) + [-1.0] * (4 - len(h.thresholds))
        vals.update({"Spacing": h.spacing, "Angle": h.angle, "Width": h.width, "Ink": h.color,
                     "Hatch Strength": h.strength})
        vals.update({f"Hatch Threshold {i + 1}": th[i] for i in range(4)})
    elif s == "XTOON":
        vals["Tint"] = level.xtoon.tint
    return vals


def set_socket(socket, value):
    if socket.type == "RGBA":
        value = (*value, 1.0) if len(value) == 3 else tuple(value)
        if tuple(socket.default_value) != tuple(value):
            socket.default_value = value
    elif socket.type == "VECTOR":
        socket.default_value = value
    elif socket.default_value != value:
        socket.default_value = value


def xtoon_image(texture: str):
    """The image for an X-Toon texture name (shipped) or path (the user's); loaded once, packed."""
    path = os.path.join(TEXTURE_DIR, f"{texture}.png") if os.sep not in texture and "." not in texture \
        else bpy.path.abspath(texture)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"X-Toon texture not found: {path}")
    img = bpy.data.images.load(path, check_existing=True)
    img.colorspace_settings.name = "sRGB"
    if img.packed_file is None:
        img.pack()   # travels with the .blend
    return img


# --------------------------------------------------------------------------------------------
# Level groups
# --------------------------------------------------------------------------------------------

def _shade_phong(b, gi):
    d = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0)
    k = b.math("MULTIPLY_ADD", d, gi.outputs["Diffuse"], gi.outputs["Ambient"])
    base = b.vmath("SCALE", gi.outputs["Color"], scale=k)
    return _add_specular(b, gi, base)


def _add_specular(b, gi, base):
    r = b.math("MAXIMUM", gi.outputs["RdotV"], 0.0)
    s = b.math("MULTIPLY", b.math("POWER", r, gi.outputs["Shininess"]), gi.outputs["Specular"])
    return b.mix(1.0, base, b.combine(s, s, s), blend="ADD", clamp=True)


def _shade_toon(b, gi):
    d = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0)
    k = gi.outputs["Tone 0"]
    for i in range(1, 5):
        step = b.math("GREATER_THAN", d, gi.outputs[f"Threshold {i}"])
        delta = b.math("SUBTRACT", gi.outputs[f"Tone {i}"], gi.outputs[f"Tone {i - 1}"])
        k = b.math("MULTIPLY_ADD", step, delta, k)
    return b.mix(1.0, b.vmath("SCALE", gi.outputs["Color"], scale=k), (0.0, 0.0, 0.0), blend="ADD", clamp=True)


def _shade_two_tone(b, gi):
    k = b.math("MULTIPLY_ADD", gi.outputs["NdotL"], 0.5, 0.5, clamp=True)
    base = b.mix(k, gi.outputs["Cool"], gi.outputs["Warm"])
    return _add_specular(b, gi, base)


def _shade_hatching(b, gi):
    light = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0)
    sep = b.node("ShaderNodeSeparateXYZ")
    b.feed(sep.inputs[0], gi.outputs["Pixel"])
    strokes = None
    for j, offset in enumerate((0.0, 90.0, 45.0, -45.0)):
        ang = b.math("RADIANS", b.math("ADD", gi.outputs["Angle"], offset))
        u = b.math("MULTIPLY_ADD", sep.outputs["X"], b.math("COSINE", ang),
                   b.math("MULTIPLY", sep.outputs["Y"], b.math("SINE", ang)))
        frac = b.math("FRACT", b.math("DIVIDE", u, gi.outputs["Spacing"]))
        line = b.math("LESS_THAN", frac, gi.outputs["Width"])
        active = b.math("LESS_THAN", light, gi.outputs[f"Hatch Threshold {j + 1}"])
        layer = b.math("MULTIPLY", line, active)
        strokes = layer if strokes is None else b.math("MAXIMUM", strokes, layer)
    w = b.math("MULTIPLY", strokes, gi.outputs["Hatch Strength"])
    return b.mix(w, gi.outputs["Color"], gi.outputs["Ink"])


def _shade_xtoon(b, gi):
    x = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0, clamp=True)
    y = b.math("MAXIMUM", gi.outputs["Depth"], 0.0, clamp=True)
    tex = b.node("ShaderNodeTexImage", XTOON_NODE, extension="EXTEND", interpolation="Linear")
    b.feed(tex.inputs["Vector"], b.combine(x, y, 0.0))
    tinted = b.mix(1.0, tex.outputs["Color"], gi.outputs["Color"], blend="MULTIPLY")
    return b.mix(gi.outputs["Tint"], tex.outputs["Color"], tinted)


_SHADERS = {"NONE": lambda b, gi: gi.outputs["Color"], "PHONG": _shade_phong, "TOON": _shade_toon,
            "TWO_TONE": _shade_two_tone, "HATCHING": _shade_hatching, "XTOON": _shade_xtoon}


def build_level_group(name: str, level):
    """Node group of one level's style stack: shading -> contours -> saturation variation."""
    shading = level.shading
    tree, gi, go = new_group(name, COMMON_INPUTS + STYLE_INPUTS[shading], [("Color", C)])
    tree[STYLE_KEY] = level_structure(level)
    b = TreeBuilder(tree)
    col = _SHADERS[shading](b, gi)
    b.column()
    if level.contours.enabled:
        # contours: |n.v| <= t, gated by the gradient magnitude (no lines in noisy soft tissue)
        edge = b.math("LESS_THAN", b.math("ABSOLUTE", gi.outputs["NdotV"]), gi.outputs["Contour Threshold"])
        if level.contours.gradient_gate > 0:   # with gate 0 the gradient grid is not even read
            gate = b.smoothstep(gi.outputs["Gradient"], gi.outputs["Contour Gate"],
                                b.math("ADD", gi.outputs["Contour Gate"], 0.1))
            edge = b.math("MULTIPLY", edge, gate)
        w = b.math("MULTIPLY", edge, gi.outputs["Contour Strength"])
        col = b.mix(w, col, gi.outputs["Contour Color"])
    b.column()
    if level.abstraction.saturation:
        # saturation variation in HSV
        sep = b.node("ShaderNodeSeparateColor", mode="HSV")
        b.feed(sep.inputs[0], col)
        comb = b.node("ShaderNodeCombineColor", mode="HSV")
        b.feed(comb.inputs[0], sep.outputs[0])
        b.feed(comb.inputs[1], b.math("MULTIPLY", sep.outputs[1], gi.outputs["Saturation Scale"], clamp=True))
        b.feed(comb.inputs[2], sep.outputs[2])
        col = comb.outputs[0]
    b.feed(go.inputs["Color"], col)
    return tree


# --------------------------------------------------------------------------------------------
# Material
# --------------------------------------------------------------------------------------------

def _level_node_name(i):
    return f"NPR Level {i}"


def _level_weight_name(i):
    return f"NPR Level Weight {i}"


def _level_filtered_name(i):
    return f"NPR Level Filtered {i}"


def _driver(socket, id_type, target, path, expression=None, extra=()):
    socket.driver_remove("default_value")
    fc = socket.driver_add("default_value")
    d = fc.driver
    d.type = "SCRIPTED" if expression else "AVERAGE"
    for var_name, var_path in ((("a", path),) + tuple(extra)):
        var = d.variables.new()
        var.name = var_name
        var.type = "SINGLE_PROP"
        var.targets[0].id_type = id_type
        var.targets[0].id = target
        var.targets[0].data_path = var_path
    if expression:
        d.expression = expression
    return fc


def build_npr_material(name: str, look, meta: dict, scene=None, material=None):
    """Create (or rebuild in place) the NPR material of a scan from a :class:`Look` and import metadata."""
    mat = material or bpy.data.materials.new(name)
    tree = mat.node_tree
    if tree is None:
        mat.use_nodes = True
        tree = mat.node_tree
    for node in list(tree.nodes):
        tree.nodes.remove(node)
    old_groups = [g for g in bpy.data.node_groups if g.get("npr_material") == mat.name]
    b = TreeBuilder(tree)

    attr = {}
    for grid in ("density", "normal", "gradient"):
        a = b.node("ShaderNodeAttribute", f"NPR {grid}", attribute_type="GEOMETRY", attribute_name=grid)
        attr[grid] = a
    geo = b.node("ShaderNodeNewGeometry", "NPR Geometry")
    cam = b.node("ShaderNodeCameraData", "NPR Camera")
    texco = b.node("ShaderNodeTexCoord", "NPR TexCoord")
    b.column()

    # level membership from the raw density: level 0 = w0, level i = (1-w0)..(1-w[i-1]) w[i]
    raw = attr["density"].outputs["Factor"]
    n_levels = len(look.levels)
    weights = [b.smoothstep(raw, 0.0, 1.0, name=_level_weight_name(i)) for i in range(n_levels - 1)]
    density, normal = raw, attr["normal"].outputs["Vector"]
    filtered = set(meta.get("filtered_grids", []))
    if "density_filtered" in filtered:
        # levels that use the 3D-filtered field: density (and normals) blended by their membership
        af = b.node("ShaderNodeAttribute", "NPR density_filtered", attribute_type="GEOMETRY",
                    attribute_name="density_filtered")
        # density = raw + sum_i member_i * use_i * (clamp(filtered, level i's range) - raw): the
        # filtered field never carries a sample into another level's densities (no bone-coloured
        # halo around a skull when only the skin is smoothed)
        share, rest, delta = None, None, None
        for i in range(n_levels):
            if i < n_levels - 1:
                member = weights[i] if rest is None else b.math("MULTIPLY", rest, weights[i])
                left = b.math("SUBTRACT", 1.0, weights[i])
                rest = left if rest is None else b.math("MULTIPLY", rest, left)
            else:
                member = rest if rest is not None else 1.0
            m = b.math("MULTIPLY", member, b.value(0.0, _level_filtered_name(i)))
            lo = b.value(0.0, f"NPR Level Range Lo {i}")
            hi = b.value(1.0, f"NPR Level Range Hi {i}")
            clamped = b.math("MINIMUM", b.math("MAXIMUM", af.outputs["Factor"], lo), hi)
            d = b.math("MULTIPLY", m, b.math("SUBTRACT", clamped, raw))
            share = m if share is None else b.math("ADD", share, m)
            delta = d if delta is None else b.math("ADD", delta, d)
        density = b.math("ADD", raw, delta)
        if "normal_filtered" in filtered:
            nf = b.node("ShaderNodeAttribute", "NPR normal_filtered", attribute_type="GEOMETRY",
                        attribute_name="normal_filtered")
            normal = b.mix(share, normal, nf.outputs["Vector"], data_type="VECTOR")
    b.column()
    vt = b.node("ShaderNodeVectorTransform", "NPR Normal To World", vector_type="VECTOR",
                convert_from="OBJECT", convert_to="WORLD")
    b.feed(vt.inputs[0], normal)
    n = b.vmath("NORMALIZE", vt.outputs[0])
    v = geo.outputs["Incoming"]
    # light: headlight (v) or a light object (drivers fill these in)
    sun = b.combine(0.0, 0.0, 1.0, name="NPR Light Axis")
    pos = b.combine(0.0, 0.0, 0.0, name="NPR Light Position")
    to_point = b.vmath("SUBTRACT", pos, geo.outputs["Position"])
    is_point = b.value(0.0, "NPR Light Is Point")
    l_obj = b.vmath("NORMALIZE", b.mix(is_point, sun, to_point, data_type="VECTOR"))
    use_obj = b.value(0.0, "NPR Use Light Object")
    # headlight: a fixed direction in camera space (+Z looks into the scene), so it follows the view
    head_cam = b.combine(0.35, -0.45, -1.0, name="NPR Headlight")
    head = b.node("ShaderNodeVectorTransform", "NPR Headlight To World", vector_type="VECTOR",
                  convert_from="CAMERA", convert_to="WORLD")
    b.feed(head.inputs[0], b.vmath("NORMALIZE", head_cam))
    l = b.vmath("NORMALIZE", b.mix(use_obj, head.outputs[0], l_obj, data_type="VECTOR"))
    b.column()
    ndotl = b.vmath("DOT_PRODUCT", n, l)
    ndotv = b.vmath("DOT_PRODUCT", n, v)
    r = b.vmath("REFLECT", b.vmath("SCALE", l, scale=-1.0), n)
    rdotv = b.vmath("DOT_PRODUCT", r, v)
    res = b.combine(512.0, 512.0, 0.0, name="NPR Resolution")
    pixel = b.vmath("MULTIPLY", texco.outputs["Window"], res)
    b.column()
    # X-Toon depth D = 1 - log(z / zmin) / log(zmax / zmin), zmin/zmax from the scan's bounding sphere
    centre_obj = b.combine(0.0, 0.0, 0.0, name="NPR Scan Centre")
    ctr = b.node("ShaderNodeVectorTransform", vector_type="POINT", convert_from="OBJECT", convert_to="WORLD")
    b.feed(ctr.inputs[0], centre_obj)
    rad_obj = b.combine(0.1, 0.0, 0.0, name="NPR Scan Radius")
    rad = b.node("ShaderNodeVectorTransform", vector_type="VECTOR", convert_from="OBJECT", convert_to="WORLD")
    b.feed(rad.inputs[0], rad_obj)
    radius = b.vmath("LENGTH", rad.outputs[0])
    z = cam.outputs["View Distance"]
    cam_pos = b.vmath("MULTIPLY_ADD", v, b.combine(z, z, z), geo.outputs["Position"])
    dist = b.vmath("DISTANCE", cam_pos, ctr.outputs[0])
    zmin = b.math("MAXIMUM", b.math("SUBTRACT", dist, radius), b.math("MULTIPLY", radius, 0.05))
    zmax = b.math("ADD", dist, radius)
    depth = b.math("SUBTRACT", 1.0, b.math("LOGARITHM", b.math("DIVIDE", z, zmin), b.math("DIVIDE", zmax, zmin)),
                   clamp=True)
    b.column()

    ramp = b.node("ShaderNodeValToRGB", "NPR Transfer Function")
    b.feed(ramp.inputs["Fac"], density)
    k = b.value(1.0, "NPR Opacity Scale")
    ext = b.math("MULTIPLY", ramp.outputs["Alpha"], k, name="NPR Extinction")
    b.column()

    colours = []
    for i, level in enumerate(look.levels):
        grp = build_level_group(f"{mat.name} · {level.name} ({level.shading})", level)
        grp["npr_material"] = mat.name
        node = b.node("ShaderNodeGroup", _level_node_name(i))
        node.node_tree = grp
        for sock, val in ((("Color", ramp.outputs["Color"]), ("NdotL", ndotl), ("NdotV", ndotv),
                           ("RdotV", rdotv), ("Gradient", attr["gradient"].outputs["Factor"]),
                           ("Pixel", pixel), ("Depth", depth))):
            b.feed(node.inputs[sock], val)
        colours.append(node.outputs["Color"])
    b.column()
    # One Emission per level, mixed as closures: outside the thin blend band a sample's weight is
    # exactly 0 or 1, and Cycles then skips the other levels' nodes entirely.
    emissions = []
    for i, colour in enumerate(colours):
        emit = b.node("ShaderNodeEmission", f"NPR Emission {i}")
        b.feed(emit.inputs["Color"], colour)
        b.feed(emit.inputs["Strength"], ext)
        emissions.append(emit.outputs[0])
    b.column()
    shader = emissions[-1]
    for i in range(len(look.levels) - 2, -1, -1):
        mix = b.node("ShaderNodeMixShader")
        b.feed(mix.inputs["Fac"], weights[i])
        b.feed(mix.inputs[1], shader)
        b.feed(mix.inputs[2], emissions[i])
        shader = mix.outputs[0]
    absorb = b.node("ShaderNodeVolumeAbsorption")
    b.feed(absorb.inputs["Color"], (0.0, 0.0, 0.0))
    b.feed(absorb.inputs["Density"], ext)
    b.column()
    add = b.node("ShaderNodeAddShader")
    b.feed(add.inputs[0], shader)
    b.feed(add.inputs[1], absorb.outputs[0])
    # Transparent samples (air, clear soft tissue) skip the style stacks: Cycles does not evaluate
    # the nodes behind a closure whose mix weight is 0. Same image, far fewer node evaluations.
    visible = b.math("GREATER_THAN", ramp.outputs["Alpha"], 0.01, name="NPR Visible")
    gate = b.node("ShaderNodeMixShader", "NPR Skip Transparent")
    b.feed(gate.inputs["Fac"], visible)
    b.feed(gate.inputs[2], add.outputs[0])
    final = gate.outputs[0]
    if aux_layers(look):
        final = _aux_branch(b, final, ext, weights, depth, n, visible)
    out = b.node("ShaderNodeOutputMaterial")
    b.feed(out.inputs["Volume"], final)
    tree[AUX_KEY] = int(aux_layers(look))

    for g in old_groups:
        if g.users == 0:
            bpy.data.node_groups.remove(g)
    scene = scene or bpy.context.scene
    for i, axis in enumerate("xy"):
        _driver(tree.nodes["NPR Resolution"].inputs[i], "SCENE", scene, f"render.resolution_{axis}",
                expression="a * p / 100", extra=(("p", "render.resolution_percentage"),))
    update_npr_material(mat, look, meta)
    return mat


def update_npr_material(mat, look, meta: dict, parts=None):
    """Apply ``look`` to a material built by :func:`build_npr_material`.

    Parameter changes set node values only; a level whose shading style changed gets its group
    rebuilt (only that one); a different number of levels rebuilds the material.
    ``parts`` limits the work to what an edit touched (the panel knows): a set of "tf" (transfer
    function), "weights" (level thresholds and blend), "lighting" and ``("level", i)``; None = all,
    and records the look on the material.
    """
    tree = mat.node_tree
    nodes = tree.nodes
    everything = parts is None
    parts = parts or ()
    if everything or "lighting" in parts:
        _light_object(look.lighting)   # fail before changing anything
    for i, level in enumerate(look.levels):
        if level.shading == "XTOON" and (everything or ("level", i) in parts):
            xtoon_image(level.xtoon.texture)
    if (sum(1 for nd in nodes if nd.name.startswith("NPR Level ") and nd.type == "GROUP") != len(look.levels)
            or bool(tree.get(AUX_KEY, 0)) != aux_layers(look)):
        return build_npr_material(mat.name, look, meta, material=mat)
    if everything or "tf" in parts:
        tf = look.transfer_function
        set_transfer_function(nodes["NPR Transfer Function"].color_ramp, tf.points())
        set_socket(nodes["NPR Opacity Scale"].outputs[0], float(tf.opacity_scale) / float(meta["scale"]))
    if everything:
        lo, hi = meta.get("tissue_bounds") or meta["bounds"]
        centre = [(a + c) / 2 for a, c in zip(lo, hi)]
        radius = math.dist(lo, hi) / 2
        for i, v in enumerate(centre):
            set_socket(nodes["NPR Scan Centre"].inputs[i], v)
        set_socket(nodes["NPR Scan Radius"].inputs[0], radius)
    if everything or "weights" in parts:
        half = look.level_blend / 2
        for i, level in enumerate(look.levels[:-1]):
            w = nodes[_level_weight_name(i)]
            set_socket(w.inputs["From Min"], level.min_density - half)
            set_socket(w.inputs["From Max"], level.min_density + half + 1e-6)
        for i, level in enumerate(look.levels):
            lo, hi = nodes.get(f"NPR Level Range Lo {i}"), nodes.get(f"NPR Level Range Hi {i}")
            if lo is not None:
                set_socket(lo.outputs[0], level.min_density)
                set_socket(hi.outputs[0], look.levels[i - 1].min_density - 1e-4 if i else 1.0)
    rebuilt = False
    for i, level in enumerate(look.levels):
        if not (everything or ("level", i) in parts):
            continue
        node = nodes[_level_node_name(i)]
        if node.node_tree.get(STYLE_KEY) != level_structure(level):
            rebuilt = True
            grp = build_level_group(f"{mat.name} · {level.name} ({level.shading})", level)
            grp["npr_material"] = mat.name
            node = _replace_group_node(tree, node, grp)
        for name, value in level_values(level).items():
            set_socket(node.inputs[name], value)
        use = nodes.get(_level_filtered_name(i))
        if use is not None:
            set_socket(use.outputs[0], 1.0 if level.filtered else 0.0)
        if level.shading == "XTOON":
            tex = node.node_tree.nodes[XTOON_NODE]
            img = xtoon_image(level.xtoon.texture)
            if tex.image != img:
                tex.image = img
    if everything or "lighting" in parts:
        _apply_lighting(mat, look.lighting)
    if everything:
        mat[LOOK_KEY] = json.dumps(look.to_dict())
    if rebuilt:
        tree.update_tag()   # a swapped group is not seen by the depsgraph otherwise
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


def _light_object(lighting):
    light = bpy.data.objects.get(lighting.light) if lighting.mode == "OBJECT" else None
    if lighting.mode == "OBJECT" and (light is None or light.type != "LIGHT"):
        raise ValueError(f"lighting.light: no light object named {lighting.light!r} in this file")
    return light


def _apply_lighting(mat, lighting):
    nodes = mat.node_tree.nodes
    light = _light_object(lighting)
    set_socket(nodes["NPR Use Light Object"].outputs[0], 1.0 if light else 0.0)
    ox, oy = lighting.headlight_offset
    head = nodes["NPR Headlight"]
    for i, val in enumerate((ox, oy, -1.0)):
        set_socket(head.inputs[i], float(val))
    axis, pos = nodes["NPR Light Axis"], nodes["NPR Light Position"]
    if light is None:
        for s in list(axis.inputs) + list(pos.inputs):
            s.driver_remove("default_value")
        return
    set_socket(nodes["NPR Light Is Point"].outputs[0], 0.0 if light.data.type == "SUN" else 1.0)
    for i in range(3):
        current = _current_driver_target(mat, f'nodes["NPR Light Axis"].inputs[{i}].default_value')
        if current is not light:
            _driver(axis.inputs[i], "OBJECT", light, f"matrix_world[2][{i}]")
            _driver(pos.inputs[i], "OBJECT", light, f"matrix_world[3][{i}]")


def _current_driver_target(mat, path):
    ad = mat.node_tree.animation_data
    if ad is None:
        return None
    for fc in ad.drivers:
        if fc.data_path == path and fc.driver.variables:
            return fc.driver.variables[0].targets[0].id
    return None
