# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender-facing node builders of ``shader_nodes`` (they import ``bpy``), imported as ``siblings``
imports the pure modules (see there why both ways)."""

if __name__.count(".") > 2:  # installed: <extension package>.npr_anatomy_addon.siblings.blender
    from ...shader_nodes import aux_layers, images, material, post
else:  # the repository root on sys.path
    from shader_nodes import aux_layers, images, material, post

__all__ = ["aux_layers", "images", "material", "post"]
