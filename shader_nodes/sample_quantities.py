# SPDX-License-Identifier: GPL-3.0-or-later
"""The NPR material's shared per-sample quantities (level weights, density, normal, n.l, n.v, r.v,
pixel, depths, curvature) that every level group reads, and the volume shader that mixes the levels'
colours as closures (see ``material`` for the whole tree)."""

from __future__ import annotations

from . import handle as names
from . import label_levels
from .lighting import build_light
from .styles import contours, filtered

NO_SURFACE = 1e-3  # of the normalised gradient (1: its 99.5th percentile): below it a sample's normal is the view's


def density_and_normal(b, look, meta, chan):
    """Level weights, the density the transfer function reads and the normal (object space)."""
    # the normal grid's vectors are the outward normal times the normalised gradient magnitude (pipeline
    # 7): one read gives both; scans imported before have a grid of their own for the magnitude
    legacy = int(meta.get("version") or 7) < 7
    attr = {
        g: b.node("ShaderNodeAttribute", f"NPR {g}", attribute_type="GEOMETRY", attribute_name=g)
        for g in ("density", "normal") + (("gradient",) if legacy else ())
    }
    raw = attr["density"].outputs["Factor"]
    n_levels = len(look.levels)
    # level membership from the raw density (and label levels' labels): level 0 = w0, level i =
    # (1-w0)..(1-w[i-1]) w[i]
    weights = label_levels.weights(b, look, meta, raw, chan)
    density, normal = raw, attr["normal"].outputs["Vector"]
    grids = set(meta.get("filtered_grids", []))
    if "density_filtered" in grids:
        af = b.node(
            "ShaderNodeAttribute", "NPR density_filtered", attribute_type="GEOMETRY", attribute_name="density_filtered"
        )
        density, share = filtered.build_density(b, raw, weights, n_levels, af.outputs["Factor"])
        if "normal_filtered" in grids:
            nf = b.node(
                "ShaderNodeAttribute",
                "NPR normal_filtered",
                attribute_type="GEOMETRY",
                attribute_name="normal_filtered",
            )
            normal = b.mix(share, normal, nf.outputs["Vector"], data_type="VECTOR")
    gradient = attr["gradient"].outputs["Factor"] if legacy else b.vmath("LENGTH", attr["normal"].outputs["Vector"])
    return weights, density, normal, gradient


def _scan_scale(b):
    """The scan object's world scale: a Value node driven by the object (``material.bind_object``), a number per
    render, so what is computed from it and other numbers (the scan's radius in world units, a pixel's
    width in object units) is folded away by Cycles and EEVEE before rendering instead of computed for
    every sample."""
    return b.math("MAXIMUM", b.value(1.0, names.SCAN_SCALE), 1e-6)


def _scan_depths(b, cam, scale):
    """(D, far) across the scan's bounding sphere, from its centre's distance to the eye (the centre taken
    to camera space, whichever view renders) and its radius (object units times the object's scale): the
    X-Toon depth D = 1 - log(z / zmin) / log(zmax / zmin) (1 near, 0 far), and far = (z - zmin) /
    (zmax - zmin) (0 near, 1 far: depth cueing's, ``styles.depth_cue``), as (z - dist) / 2r + 1/2, clamped:
    two nodes per sample besides the centre's. Each is only evaluated where a level uses it."""
    ctr = b.node("ShaderNodeVectorTransform", vector_type="POINT", convert_from="OBJECT", convert_to="CAMERA")
    b.feed(ctr.inputs[0], b.combine(0.0, 0.0, 0.0, name=names.SCAN_CENTRE))
    radius = b.math("MULTIPLY", b.vmath("LENGTH", b.combine(0.1, 0.0, 0.0, name=names.SCAN_RADIUS)), scale)
    dist = b.vmath("LENGTH", ctr.outputs[0])
    z = cam.outputs["View Distance"]
    far = b.math("MULTIPLY_ADD", b.math("SUBTRACT", z, dist), b.math("DIVIDE", 0.5, radius), 0.5, clamp=True)
    near_side, far_side = b.math("SUBTRACT", dist, radius), b.math("ADD", dist, radius)
    zmin = b.math("MAXIMUM", near_side, b.math("MULTIPLY", radius, 0.05))
    depth = b.math(
        "SUBTRACT", 1.0, b.math("LOGARITHM", b.math("DIVIDE", z, zmin), b.math("DIVIDE", far_side, zmin)), clamp=True
    )
    return depth, far


def sample_quantities(b, normal_obj, gradient, meta, chan):
    """The inputs every level group gets (besides the colour), and the world normal n."""
    geo = b.node("ShaderNodeNewGeometry", "NPR Geometry")
    cam = b.node("ShaderNodeCameraData", names.CAMERA)
    texco = b.node("ShaderNodeTexCoord", "NPR TexCoord")
    b.column()
    vt = b.node(
        "ShaderNodeVectorTransform",
        "NPR Normal To World",
        vector_type="VECTOR",
        convert_from="OBJECT",
        convert_to="WORLD",
    )
    b.feed(vt.inputs[0], normal_obj)
    v = geo.outputs["Incoming"]
    b.column()
    scale = _scan_scale(b)
    # where the density is uniform its gradient is 0 and no surface has a direction: there the normal is the
    # view's (a tiny bias, nothing beside a real gradient), so tissue seen through an open cut (the scan's box
    # where its field of view ends, a section) reads as a face turned to the viewer, not as a contour
    bias = b.math("MULTIPLY", scale, NO_SURFACE)
    n = b.vmath("NORMALIZE", b.vmath("MULTIPLY_ADD", v, b.combine(bias, bias, bias), vt.outputs[0]))
    light = build_light(b, geo, names)
    b.column()
    r = b.vmath("REFLECT", b.vmath("SCALE", light, scale=-1.0), n)
    res = b.combine(512.0, 512.0, 0.0, name=names.RESOLUTION)
    quantities = {
        "NdotL": b.vmath("DOT_PRODUCT", n, light),
        "NdotV": b.vmath("DOT_PRODUCT", n, v),
        "RdotV": b.vmath("DOT_PRODUCT", r, v),
        "Gradient": gradient,
        "Pixel": b.vmath("MULTIPLY", texco.outputs["Window"], res),
    }
    b.column()
    quantities["Depth"], quantities["Far"] = _scan_depths(b, cam, scale)
    quantities["Normal"] = n
    lay = meta.get("label_layout") or {}
    if "curvature" in lay:  # contours of a width in pixels (the derived curvature grids)
        b.column()
        v_raw = b.node("ShaderNodeVectorTransform", vector_type="VECTOR", convert_from="WORLD", convert_to="OBJECT")
        b.feed(v_raw.inputs[0], v)
        diagonal, off_diagonal = chan.vectors(lay["curvature"])
        quantities["View Curvature"] = contours.view_curvature(b, diagonal, off_diagonal, v_raw.outputs[0])
        quantities["Pixel Size"] = contours.pixel_size(b, cam.outputs["View Z Depth"], scale)
    return quantities, n


def position_name(i: int) -> str:
    """Level ``i``'s "Level Position" node: the density mapped from the level's range to 0..1."""
    return f"NPR Level Position {i}"


def level_position(b, density, i):
    """density x a + c, clamped (a and c from the level's range: ``material._apply_weights``); a Math node is
    cheaper per sample than a Map Range."""
    return b.math("MULTIPLY_ADD", density, 1.0, 0.0, clamp=True, name=position_name(i))


def _emission(b, i, colour, ext):
    emit = b.node("ShaderNodeEmission", names.emission_name(i))
    b.feed(emit.inputs["Color"], colour)
    b.feed(emit.inputs["Strength"], ext)
    return emit.outputs[0]


def _absorb(b, ext):
    absorb = b.node("ShaderNodeVolumeAbsorption")
    b.feed(absorb.inputs["Color"], (0.0, 0.0, 0.0))
    b.feed(absorb.inputs["Density"], ext)
    return absorb.outputs[0]


def _add(b, a, c):
    add = b.node("ShaderNodeAddShader")
    b.feed(add.inputs[0], a)
    b.feed(add.inputs[1], c)
    return add.outputs[0]


def volume_shader(b, colours, weights, exts, visible=None):
    """One Emission per level, mixed as closures (outside the thin blend band a sample's weight is
    exactly 0 or 1, and Cycles then skips the other levels' nodes entirely), plus absorption: one for
    all levels when they share one extinction, else one per level, with its own gate (``visible``)
    on its own opacity."""
    closures = []
    for i, colour in enumerate(colours):
        emit = _emission(b, i, colour, exts[i])
        if visible is None:
            closures.append(emit)
            continue
        gate = b.node("ShaderNodeMixShader", f"NPR Skip Transparent {i}")
        b.feed(gate.inputs["Fac"], b.math("GREATER_THAN", visible[i], 0.01))
        b.feed(gate.inputs[2], _add(b, emit, _absorb(b, exts[i])))
        closures.append(gate.outputs[0])
    b.column()
    shader = closures[-1]
    for i in range(len(colours) - 2, -1, -1):
        mix = b.node("ShaderNodeMixShader")
        b.feed(mix.inputs["Fac"], weights[i])
        b.feed(mix.inputs[1], shader)
        b.feed(mix.inputs[2], closures[i])
        shader = mix.outputs[0]
    if visible is not None:
        return shader
    b.column()
    return _add(b, shader, _absorb(b, exts[0]))
