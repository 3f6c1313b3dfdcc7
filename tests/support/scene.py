# SPDX-License-Identifier: GPL-3.0-or-later
"""What a test asks of a Blender scene: datablock counts, an empty image-space stack."""

from __future__ import annotations

import bpy

from shader_nodes import post as post_nodes


def scene_counts():
    return (len(bpy.data.objects), len(bpy.data.volumes), len(bpy.data.materials), len(bpy.data.cameras))


def no_post_effects(scene) -> bool:
    """The scene's compositor holds no image-space effect: no tree, or only the one that denoises the
    alpha when Cycles denoises (the same nodes as a tree built with no stack)."""
    tree = scene.compositing_node_group
    if tree is None:
        return True
    ref = post_nodes.build_post_tree("NPR reference", None, "TRANSPARENT", {"BEAUTY": "ViewLayer"}, None, "FAST")
    try:
        return sorted(n.bl_idname for n in tree.nodes) == sorted(n.bl_idname for n in ref.nodes)
    finally:
        bpy.data.node_groups.remove(ref)
