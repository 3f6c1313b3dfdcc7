# SPDX-License-Identifier: GPL-3.0-or-later
"""What an illustration looks like: the typed look, transfer function, illustrations, config files, Slicer presets."""

__all__ = [
    "config_files",
    "gallery_looks",
    "illustration",
    "image_refs",
    "levels",
    "model",
    "placement",
    "slicer_presets",
    "transfer",
    "transfer_edit",
]
