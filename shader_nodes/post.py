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

from .build import interface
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
        size = max(1.0, 2.0 * float(sigma))  # Blender's Gaussian size ~ 2 sigma (pixels, per axis)
        n.inputs["Size"].default_value = (size, size)
        self.feed(n.inputs["Image"], image)
        return n.outputs[0]


DENOISE_QUALITY = {"HIGH": "High", "BALANCED": "Balanced", "FAST": "Fast"}
CLEAR_ALPHA = 0.5 / 255.0


def denoised_alpha(c: _C, image: Any, quality: str) -> tuple:
    """``image`` (premultiplied RGBA whose colour the renderer has denoised) with its alpha denoised
    too: OpenImageDenoise on the alpha as a grey image (the renderer's denoiser leaves alpha as
    rendered, so translucent tissue would speckle). The colour is then clamped to the new alpha
    (premultiplied colour never exceeds its alpha): where the colour's denoiser spread a little colour
    into clear pixels, they stay clear instead of carrying colour at alpha 0. Returns (image, alpha)."""
    sep = c.node("CompositorNodeSeparateColor", "NPR Alpha")
    c.feed(sep.inputs[0], image)
    dn = c.node("CompositorNodeDenoise", "NPR Denoise Alpha")
    c.feed(dn.inputs["Image"], c.gray(sep.outputs["Alpha"]))
    dn.inputs["HDR"].default_value = False
    dn.inputs["Prefilter"].default_value = "None"
    dn.inputs["Quality"].default_value = DENOISE_QUALITY[quality]
    grey = c.node("CompositorNodeSeparateColor", "NPR Denoised Alpha")
    c.feed(grey.inputs[0], dn.outputs[0])
    alpha = c.math("MAXIMUM", grey.outputs["Red"], 0.0, clamp=True)  # clamp: [0, 1]
    # the denoiser leaves faint values around the scan: below half an 8-bit step they are clear
    alpha = c.math("MULTIPLY", alpha, c.math("GREATER_THAN", alpha, CLEAR_ALPHA))
    out = c.node("CompositorNodeCombineColor", "NPR Set Alpha")
    for i, ch in enumerate(("Red", "Green", "Blue")):
        c.feed(out.inputs[i], c.math("MINIMUM", sep.outputs[ch], alpha))
    c.feed(out.inputs[3], alpha)
    return out.outputs[0], alpha


def build_post_tree(
    name: str, post: Any, background: Any, layers: dict, tree: bpy.types.NodeTree | None = None, denoise_alpha: str = ""
) -> bpy.types.NodeTree:
    """Compositor tree for ``post`` (a ``look.PostStack``, None: no effects): each effect of the registry
    (``effects.EFFECTS``) that is on, in stack order. ``layers``: view-layer names for "BEAUTY",
    and (when the stack needs them) "FOCUS_MASK", "AUX"; ``background``: "TRANSPARENT" or an
    (r, g, b) colour composited under the result; ``denoise_alpha``: a denoising quality (HIGH,
    BALANCED, FAST) when the renderer denoises the colour: the alpha is denoised first
    (:func:`denoised_alpha`)."""
    if tree is None:
        tree = bpy.data.node_groups.new(name, "CompositorNodeTree")
        interface(tree).new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    tree.nodes.clear()
    tree[TREE_KEY] = 1
    c = _C(tree)
    beauty = c.node("CompositorNodeRLayers", "NPR Beauty", layer=layers["BEAUTY"])
    image, alpha = beauty.outputs["Image"], beauty.outputs["Alpha"]
    if denoise_alpha:
        image, alpha = denoised_alpha(c, image, denoise_alpha)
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

    inp = Inputs(image, image, aux, mask_image, where)
    for effect, settings in post.active() if post is not None else ():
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
