# SPDX-License-Identifier: GPL-3.0-or-later
"""Looks: read from a file, read off a scan object, applied to one, saved as a portable look file."""

from __future__ import annotations

import dataclasses
import json
import os

import bpy

from ..core.errors import NprAnatomyError
from ..io.import_settings import ImportSettings
from ..look import config_files
from ..look.illustration import Camera, Illustration, Output
from ..look.model import Look
from ..scene import scan_object
from ..siblings import handle
from ..ui import props


def load_look(path: str | os.PathLike, *, allow_outside: bool = False) -> Illustration:
    """Read a look file or illustration config (TOML): the look, camera and output it holds.

    Args:
        path: the file.
        allow_outside: let the look name images outside its own folder (refused by default: a look
            file from elsewhere is untrusted input).

    Returns:
        The illustration the file describes (`scan` empty for a look file).

    Raises:
        NprAnatomyError: the file cannot be read, or a key or value is wrong (named in the message).

    Examples:
        ```python
        ill = api.load_look("sample_configs/toon_bone.toml")
        ill.look.levels[0].shading      # 'TOON'
        ```
    """
    return config_files.load(os.fspath(path), need_scan=False, allow_outside=allow_outside)


def _has_panel(obj: bpy.types.Object) -> bool:
    """Whether the add-on is registered and the object's panel properties hold its look."""
    return getattr(getattr(obj, props.ROOT, None), "initialized", False)


def look_of(obj: bpy.types.Object) -> Look:
    """The look a scan object shows: the panel's (with the add-on registered), else its material's.

    Raises:
        NprAnatomyError: `obj` is not a scan object of NPR Anatomy.
    """
    if _has_panel(obj):
        return props.read_look(obj)
    mat = obj.data.materials[0] if obj.data.materials else None
    if mat is None or handle.LOOK_KEY not in mat:
        raise NprAnatomyError(f"{obj.name}: not a scan object of NPR Anatomy (no look on its material)")
    return Look.from_dict(json.loads(mat[handle.LOOK_KEY]))


def apply_look(obj: bpy.types.Object, look: Look | Illustration | str | os.PathLike) -> Look:
    """Give a scan object a look: a `Look`, an `Illustration` (its look), or a look file.

    The material follows (values set; a changed style rebuilds its level); with the add-on
    registered, the panel shows the new look too.

    Returns:
        The look, validated.

    Examples:
        ```python
        look = api.Look()
        look.levels[0].shading = "HATCHING"
        api.apply_look(obj, look)
        ```
    """
    if isinstance(look, (str, os.PathLike)):
        look = load_look(look).look
    elif isinstance(look, Illustration):
        look = look.look
    look = look.copy().validate()
    if _has_panel(obj):
        props.store(obj, look)
    else:
        scan_object.apply_look(obj, look, validated=True)
    return look


def illustration_of(
    obj: bpy.types.Object, look: Look | None = None, camera: Camera | None = None, output: Output | None = None
) -> Illustration:
    """The illustration of a scan object: its scan and import settings, and `look`, `camera`, `output`
    (default: what the object has, or the defaults)."""
    if _has_panel(obj):
        ill = props.read_illustration(obj)
    else:
        info = scan_object.scan_info(obj)
        ill = Illustration(
            info.source,
            ImportSettings.from_dict(info.settings, "import"),
            look_of(obj),
            Camera(),
            Output(),
            labels=info.label_sources.get("labels", ""),
        )
    return dataclasses.replace(ill, look=look or ill.look, camera=camera or ill.camera, output=output or ill.output)


def save_look(
    path: str | os.PathLike,
    look: Look | Illustration | bpy.types.Object,
    *,
    camera: Camera | None = None,
    output: Output | None = None,
) -> str:
    """Write a look file (TOML) that applies to any scan.

    Args:
        path: the file to write.
        look: a `Look`, an `Illustration`, or a scan object (its current look, camera and output).
        camera: the view saved with it (default: the illustration's or object's, else the default view).
        output: the output settings saved with it (as `camera`).

    Returns:
        The path written.

    Examples:
        ```python
        api.save_look("my_look.toml", obj)
        ```
    """
    if isinstance(look, bpy.types.Object):
        ill = illustration_of(look, camera=camera, output=output)
    elif isinstance(look, Illustration):
        ill = dataclasses.replace(look, camera=camera or look.camera, output=output or look.output)
    else:
        ill = Illustration("", ImportSettings(), look, camera or Camera(), output or Output())
    return config_files.save(dataclasses.replace(ill, scan="", import_settings=ImportSettings()), os.fspath(path))
