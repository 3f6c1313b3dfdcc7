# SPDX-License-Identifier: GPL-3.0-or-later
"""The image-space (multi-pass) stage: a compositor node tree built from a ``PostStack``.

    beauty (view layer 0) ----------------------------> abstraction (Kuwahara / bilateral),
    focus mask (view layer "NPR Focus Mask") ------┐       mixed in where the mask says
    depth / normal (view layer "NPR Aux") ---------┴--> edges (Sobel / Prewitt / DoG) on the image
                                                        or an auxiliary image, drawn in a colour
                                                        where the mask says -> background -> out

The auxiliary images come from the same material: it reads the view layer's ``npr_layer_mode``
(``shader_nodes.aux_layers``), so one render of the scene renders every layer the stack needs.
Plain values in, a node tree out; ``npr_anatomy_addon.scene.setup_post`` wires it to a scene.
"""

from __future__ import annotations

from typing import Any

import bpy

from .effects import Inputs

FOCUS_LAYER = "NPR Focus Mask"
AUX_LAYER = "NPR Aux"
TREE_KEY = "npr_anatomy_post"


class _C:
    """Tiny compositor-tree builder (like ``build.TreeBuilder`` for shader trees)."""

    def __init__(self, tree):
        self.tree, self.x = tree, 0

    def node(self, idname, name=None, **props):
        n = self.tree.nodes.new(idname)
        if name:
            n.name = n.label = name
        for k, v in props.items():
            setattr(n, k, v)
        n.location = (self.x, -120 * (len(self.tree.nodes) % 8))
        self.x += 60
        return n

    def feed(self, socket, value):
        if isinstance(value, bpy.types.NodeSocket):
            self.tree.links.new(value, socket)
        elif value is not None:
            socket.default_value = value

    def math(self, op, a, b=0.0, clamp=False):
        n = self.node("ShaderNodeMath", operation=op, use_clamp=clamp)
        self.feed(n.inputs[0], a)
        self.feed(n.inputs[1], b)
        return n.outputs[0]

    def mix(self, fac, a, b):
        n = self.node("ShaderNodeMix", data_type="RGBA", blend_type="MIX", clamp_factor=True)
        self.feed(n.inputs[0], fac)
        self.feed(n.inputs[6], a)
        self.feed(n.inputs[7], b)
        return n.outputs[2]

    def luminance(self, image):
        n = self.node("CompositorNodeRGBToBW")
        self.feed(n.inputs[0], image)
        return n.outputs[0]

    def gray(self, value):
        n = self.node("CompositorNodeCombineColor")
        for i in range(3):
            self.feed(n.inputs[i], value)
        n.inputs[3].default_value = 1.0
        return n.outputs[0]

    def blur(self, image, sigma):
        n = self.node("CompositorNodeBlur")
        n.inputs["Type"].default_value = "Gaussian"
        size = max(1.0, 2.0 * float(sigma))      # Blender's Gaussian size ~ 2 sigma (pixels, per axis)
        n.inputs["Size"].default_value = (size, size)
        self.feed(n.inputs["Image"], image)
        return n.outputs[0]


def build_post_tree(name: str, post: Any, background: Any, layers: dict,
                    tree: bpy.types.NodeTree | None = None) -> bpy.types.NodeTree:
    """Compositor tree for ``post`` (a ``look.PostStack``): each effect of the registry
    (``effects.EFFECTS``) that is on, in stack order. ``layers``: view-layer names for "BEAUTY",
    and (when the stack needs them) "FOCUS_MASK", "AUX"; ``background``: "TRANSPARENT" or an
    (r, g, b) colour composited under the result."""
    if tree is None:
        tree = bpy.data.node_groups.new(name, "CompositorNodeTree")
        tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    tree.nodes.clear()
    tree[TREE_KEY] = 1
    c = _C(tree)
    beauty = c.node("CompositorNodeRLayers", "NPR Beauty", layer=layers["BEAUTY"])
    alpha = beauty.outputs["Alpha"]
    focus, mask_image = None, None
    if "FOCUS_MASK" in layers:
        rl = c.node("CompositorNodeRLayers", "NPR Focus Mask", layer=layers["FOCUS_MASK"])
        # the focus level's share of each pixel's opacity (0..1 inside the anatomy)
        focus = c.math("DIVIDE", rl.outputs["Alpha"], c.math("MAXIMUM", alpha, 1e-3), clamp=True)
        mask_image = c.gray(rl.outputs["Alpha"])
    aux = c.node("CompositorNodeRLayers", "NPR Aux", layer=layers["AUX"]).outputs["Image"] if "AUX" in layers else None

    def where(w):
        if w == "ALL" or focus is None:
            return 1.0
        return focus if w == "FOCUS" else c.math("SUBTRACT", 1.0, focus, clamp=True)

    inp = Inputs(beauty.outputs["Image"], beauty.outputs["Image"], aux, mask_image, where)
    for effect, settings in post.active():
        inp.image = effect.build(c, inp, settings)
    image = inp.image
    if background != "TRANSPARENT":
        bg = c.node("CompositorNodeAlphaOver", "NPR Background")
        bg.inputs["Background"].default_value = (*background, 1.0)
        c.feed(bg.inputs["Foreground"], image)
        image = bg.outputs["Image"]
    out = c.node("NodeGroupOutput")
    c.feed(out.inputs[0], image)
    return tree
