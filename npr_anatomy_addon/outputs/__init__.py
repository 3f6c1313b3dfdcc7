# SPDX-License-Identifier: GPL-3.0-or-later
"""What a render produces beyond the PNG: EXR layers, turntables, line-art SVG, marks, galleries."""

__all__ = ["gallery", "line_art", "marks", "render_outputs"]
