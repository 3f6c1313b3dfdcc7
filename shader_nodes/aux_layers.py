# SPDX-License-Identifier: GPL-3.0-or-later
"""The material's auxiliary images for the image-space stack, chosen per view layer.

The material reads the view layer's ``npr_layer_mode`` (a View Layer attribute): 0 the beauty,
1 the focus mask (white, the first level's share of the extinction), 2 depth (X-Toon D: 1 near,
0 far), 3 the normal in camera space (0.5 + n/2). One render of the scene renders every layer the
stack needs; the beauty's nodes are behind a closure weight of 0 in the auxiliary layers.
"""

from __future__ import annotations

from typing import Any

from . import handle as names

LAYER_MODE = "npr_layer_mode"  # view-layer property read by the material
LAYER_MODES = {"BEAUTY": 0, "FOCUS_MASK": 1, "DEPTH": 2, "NORMAL": 3}


def needs_aux(look: Any) -> bool:
    """Whether the material needs the auxiliary-image branch (the look's image-space stack uses
    a mask, depth or normal image)."""
    post = getattr(look, "post", None)
    return bool(post is not None and post.aux_modes())


def _volume(b, colour, extinction):
    emit = b.node("ShaderNodeEmission", "NPR Aux Emission")
    b.feed(emit.inputs["Color"], colour)
    b.feed(emit.inputs["Strength"], extinction)
    absorb = b.node("ShaderNodeVolumeAbsorption")
    b.feed(absorb.inputs["Color"], (0.0, 0.0, 0.0))
    b.feed(absorb.inputs["Density"], extinction)
    add = b.node("ShaderNodeAddShader")
    b.feed(add.inputs[0], emit.outputs[0])
    b.feed(add.inputs[1], absorb.outputs[0])
    return add.outputs[0]


def build_aux(b: Any, beauty: Any, ext: Any, weights: list, depth: Any, normal: Any, visible: Any) -> Any:
    """The beauty closure, or an auxiliary image's, by the view layer's mode."""
    mode = b.node("ShaderNodeAttribute", names.LAYER_MODE, attribute_type="VIEW_LAYER", attribute_name=LAYER_MODE)
    m = mode.outputs["Fac"]
    cam_n = b.node("ShaderNodeVectorTransform", vector_type="VECTOR", convert_from="WORLD", convert_to="CAMERA")
    b.feed(cam_n.inputs[0], normal)
    ncol = b.vmath("MULTIPLY_ADD", cam_n.outputs[0], b.combine(0.5, 0.5, 0.5), b.combine(0.5, 0.5, 0.5))
    col = b.mix(b.math("GREATER_THAN", m, 2.5), b.combine(depth, depth, depth), ncol)
    col = b.mix(b.math("GREATER_THAN", m, 1.5), (1.0, 1.0, 1.0, 1.0), col)
    focus_share = weights[0] if weights else 1.0
    # depth and normal images: 8x the extinction, so they show the first surface the eye meets
    # (a translucent shell's front, not an average of front and back: sharper lines, less noise)
    share = b.mix(b.math("GREATER_THAN", m, 1.5), focus_share, 8.0, data_type="FLOAT")
    gate = b.node("ShaderNodeMixShader", "NPR Aux Skip Transparent")  # as the beauty: no closure in air
    b.feed(gate.inputs["Fac"], visible)
    b.feed(gate.inputs[2], _volume(b, col, b.math("MULTIPLY", ext, share)))
    pick = b.node("ShaderNodeMixShader", "NPR Layer Pick")
    b.feed(pick.inputs["Fac"], b.math("GREATER_THAN", m, 0.5))
    b.feed(pick.inputs[1], beauty)
    b.feed(pick.inputs[2], gate.outputs[0])
    return pick.outputs[0]
