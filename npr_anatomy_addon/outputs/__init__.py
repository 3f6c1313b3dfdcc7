# SPDX-License-Identifier: GPL-3.0-or-later
"""What a render produces beyond the PNG: EXR layers, turntables, line-art SVG, marks, galleries, meshes."""

__all__ = [
    "contact_sheet",
    "exr_layers",
    "gallery",
    "line_art",
    "marks",
    "mesh_surfaces",
    "meshes",
    "render_outputs",
    "svg_writer",
]
