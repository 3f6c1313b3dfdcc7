# SPDX-License-Identifier: GPL-3.0-or-later
"""Add-on preferences (cache folder, default scale) and where the cache goes."""

from __future__ import annotations

import os
from typing import Any

import bpy

from ..volume.pipeline import user_cache_dir

# The add-on's module name as Blender knows it: the extension package (parent of this package) when
# installed, or this package itself when registered directly (tests, scripts).
ADDON_ID = __package__.rsplit(".", 2)[0]  # bl_ext.<repo>.npr_anatomy installed
BLEND_CACHE = "//npr_anatomy_cache"


# One place for the defaults: the properties below and ``value`` (add-on not registered) use them.
DEFAULTS = {
    "cache_dir": "",
    "scale": 0.001,
    "memory_limit": 0.0,
    "look_library": "",
    "allow_outside_files": False,
    "debug": False,
}


class NPR_ANATOMY_AddonPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    cache_dir: bpy.props.StringProperty(
        name="Cache folder",
        description="Where imported scans are stored as .vdb grids. Empty: a folder 'npr_anatomy_cache' "
        "beside the saved .blend, or the per-user cache folder for unsaved files",
        subtype="DIR_PATH",
        default=DEFAULTS["cache_dir"],
    )
    scale: bpy.props.FloatProperty(
        name="Default scale",
        description="Blender units per millimetre for new imports (0.001: real size, 1 mm = 1 mm)",
        default=DEFAULTS["scale"],
        min=1e-6,
        max=1000.0,
        precision=4,
    )

    memory_limit: bpy.props.FloatProperty(
        name="Memory limit (GB)",
        description="Most memory an import may need; a larger scan is refused before "
        "anything is read (0: three quarters of this machine's memory)",
        default=DEFAULTS["memory_limit"],
        min=0.0,
        max=1e5,
        soft_max=512.0,
        precision=1,
    )
    allow_outside_files: bpy.props.BoolProperty(
        name="Looks may use outside files",
        default=DEFAULTS["allow_outside_files"],
        description="Let a look file use images outside its own folder and the shipped textures. Off: such a "
        "look is refused, so a shared look cannot pull a private file into your .blend",
    )
    look_library: bpy.props.StringProperty(
        name="Look library",
        subtype="DIR_PATH",
        default=DEFAULTS["look_library"],
        description="Folder of your own looks: Save Look offers it, the presets menu lists its looks (with "
        "thumbnails) after the shipped ones. Empty: the extension's user folder 'looks'",
    )
    debug: bpy.props.BoolProperty(
        name="Debug",
        default=DEFAULTS["debug"],
        description="Print the traceback of a failure to the system console, not only its message",
    )

    def draw(self, context: bpy.types.Context) -> None:
        col = self.layout.column()
        col.prop(self, "cache_dir")
        col.label(text=f"Now: {cache_dir_for(context)}")
        col.prop(self, "scale")
        col.prop(self, "memory_limit")
        col.prop(self, "look_library")
        col.prop(self, "allow_outside_files")
        col.prop(self, "debug")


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


def value(name: str, context: bpy.types.Context | None = None) -> Any:
    """A preference's value, or its declared default when the add-on is not registered (scripts)."""
    prefs = preferences(context)
    if prefs is not None:
        return getattr(prefs, name)
    return DEFAULTS[name]


def memory_limit(context: bpy.types.Context | None = None) -> float:
    """Bytes an import may need (0: automatic)."""
    return value("memory_limit", context) * 1e9


def allow_outside_files(context: bpy.types.Context | None = None) -> bool:
    return bool(value("allow_outside_files", context))


def look_library(context: bpy.types.Context | None = None) -> str:
    return value("look_library", context).strip()


def debug(context: bpy.types.Context | None = None) -> bool:
    return bool(value("debug", context))


def default_scale(context: bpy.types.Context | None = None) -> float:
    return value("scale", context)


CLASSES = [NPR_ANATOMY_AddonPreferences]
