# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender scene: the scan object and its material, the framing camera, the compositor."""

__all__ = ["camera", "compositor", "scan_object"]
