# SPDX-License-Identifier: GPL-3.0-or-later
"""Add-on preferences (cache folder, default scale) and where the cache goes."""

from __future__ import annotations

import os
from typing import Any

import bpy

from .pipeline import user_cache_dir

# The add-on's module name as Blender knows it: the extension package (parent of this package) when
# installed, or this package itself when registered directly (tests, scripts).
ADDON_ID = __package__.rpartition(".")[0] or __package__
BLEND_CACHE = "//npr_anatomy_cache"


class NPR_ANATOMY_AddonPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    cache_dir: bpy.props.StringProperty(
        name="Cache folder",
        description="Where imported scans are stored as .vdb grids. Empty: a folder 'npr_anatomy_cache' "
                    "beside the saved .blend, or the per-user cache folder for unsaved files",
        subtype="DIR_PATH", default="")
    scale: bpy.props.FloatProperty(
        name="Default scale", description="Blender units per millimetre for new imports "
        "(0.001: real size, 1 mm = 1 mm)", default=0.001, min=1e-6, max=1000.0, precision=4)

    def draw(self, context: bpy.types.Context) -> None:
        col = self.layout.column()
        col.prop(self, "cache_dir")
        col.label(text=f"Now: {cache_dir_for(context)}")
        col.prop(self, "scale")


def preferences(context: bpy.types.Context | None = None) -> Any:
    context = context or bpy.context
    addon = context.preferences.addons.get(ADDON_ID)
    return addon.preferences if addon else None


def cache_dir_for(context: bpy.types.Context | None = None) -> str:
    """The cache folder for this session: preference, else beside the .blend, else per-user."""
    prefs = preferences(context)
    if prefs and prefs.cache_dir.strip():
        return os.path.abspath(bpy.path.abspath(prefs.cache_dir.strip()))
    if bpy.data.filepath:
        return os.path.abspath(bpy.path.abspath(BLEND_CACHE))
    try:
        return bpy.utils.extension_path_user(ADDON_ID, path="cache", create=False)
    except (ValueError, AttributeError, KeyError):
        return user_cache_dir()


def default_scale(context: bpy.types.Context | None = None) -> float:
    prefs = preferences(context)
    return prefs.scale if prefs else 0.001


CLASSES = [NPR_ANATOMY_AddonPreferences]
