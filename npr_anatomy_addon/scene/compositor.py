# SPDX-License-Identifier: GPL-3.0-or-later
"""The image-space stage on a scene: the compositor tree of ``look.post`` and the auxiliary view
layers it reads."""

from __future__ import annotations

from typing import Any

import bpy

from ..siblings.blender import aux_layers as aux_nodes
from ..siblings.blender import post as post_nodes

AUX_FLAG = "npr_anatomy_aux"


def beauty_layer(scene: bpy.types.Scene) -> bpy.types.ViewLayer:
    return next(vl for vl in scene.view_layers if not vl.get(AUX_FLAG))


def aux_layers(scene: bpy.types.Scene) -> list:
    return [vl for vl in scene.view_layers if vl.get(AUX_FLAG)]


def _remove_post(scene, tree, ours):
    for vl in aux_layers(scene):
        scene.view_layers.remove(vl)
    if ours:
        scene.compositing_node_group = None
        if tree.users == 0:
            bpy.data.node_groups.remove(tree)


def _wanted_layers(post) -> dict:
    """Auxiliary view layer name -> the material's layer mode for it."""
    need = post.aux_modes()
    want = {}
    if "FOCUS_MASK" in need:
        want[post_nodes.FOCUS_LAYER] = aux_nodes.LAYER_MODES["FOCUS_MASK"]
    for mode in ("DEPTH", "NORMAL"):
        if mode in need:
            want[post_nodes.AUX_LAYER] = aux_nodes.LAYER_MODES[mode]
    return want


def alpha_denoising(scene: bpy.types.Scene) -> str:
    """The denoising quality the alpha needs ("": none): Cycles denoises a render's colour but not
    its alpha. (A coloured background is then composited under the result, like a stack's: the
    denoiser would move its exact colour near the image's edges.)"""
    c = scene.cycles
    return c.denoising_quality if scene.render.engine == "CYCLES" and c.use_denoising else ""


def setup_post(scene: bpy.types.Scene, look: Any, background: Any = "TRANSPARENT") -> bpy.types.NodeTree | None:
    """Set up (or remove) the image-space stage of ``look.post`` (``look`` None: no stack) on ``scene``:
    the compositor tree and the auxiliary view layers it reads (focus mask, depth or normal image;
    each renders the same scene, its material switching on the view layer's ``npr_layer_mode``). Works for F12 in the UI
    and background renders, in Cycles and EEVEE; the viewport's live preview shows the beauty only.

    The stack needs alpha in every layer, so the film is transparent while it is on and a coloured
    background is composited at the end instead. When Cycles denoises the colour (the render quality
    says so), the tree denoises the alpha as well, with or without a stack, and composites a
    coloured background the same way (the film is then transparent too)."""
    post = look.post if look is not None else None
    enabled = post is not None and post.enabled
    tree = scene.compositing_node_group
    ours = tree is not None and tree.get(post_nodes.TREE_KEY)
    denoise = alpha_denoising(scene)
    if not enabled and not denoise:
        return _remove_post(scene, tree, ours)
    if not enabled and tree is not None and not ours:
        return None  # the user's own compositor tree is left alone (its alpha then is as rendered)
    want = _wanted_layers(post) if enabled else {}
    for vl in aux_layers(scene):
        if vl.name not in want:
            scene.view_layers.remove(vl)
    beauty = beauty_layer(scene)
    beauty[aux_nodes.LAYER_MODE] = 0
    layers = {"BEAUTY": beauty.name}
    for name, mode in want.items():
        vl = scene.view_layers.get(name) or scene.view_layers.new(name)
        vl[AUX_FLAG] = 1
        vl[aux_nodes.LAYER_MODE] = mode
        vl.use = True
        # masks and depth need few samples: a quarter of the beauty's, 1 to 4 (PREVIEW and DRAFT 1, FINAL 3;
        # Cycles only: EEVEE renders every view layer with the scene's samples)
        vl.samples = min(4, max(1, scene.cycles.samples // 4))
        vl.cycles.use_denoising = False  # masks and data images: a denoiser's smoothing is not theirs
        layers["FOCUS_MASK" if name == post_nodes.FOCUS_LAYER else "AUX"] = name
    tree = post_nodes.build_post_tree(
        "NPR Anatomy Post", post if enabled else None, background, layers, tree if ours else None, denoise
    )
    scene.compositing_node_group = tree
    scene.render.use_compositing = True
    scene.render.film_transparent = True
    return tree
