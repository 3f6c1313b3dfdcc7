# SPDX-License-Identifier: GPL-3.0-or-later
"""Meshes out: each surface a look shows, as glTF binary, STL and OBJ files in millimetres."""

from __future__ import annotations

import os
from typing import Any, Callable

import bpy

from ..look.model import Look
from ..outputs import meshes
from .looks import look_of


def export_meshes(
    obj: bpy.types.Object,
    folder: str | os.PathLike,
    look: Look | None = None,
    *,
    formats: Any = ("glb", "stl", "obj"),
    faces: int = 50_000,
    progress: Callable[[int, int, str], None] | None = None,
) -> list[str]:
    """Write each surface `look` (default: the object's) shows on a scan object as meshes in millimetres.

    One mesh per visible level (per visible label, for label levels): `NAME.glb`, `NAME.stl`, `NAME.obj`
    in `folder` (made if missing), smoothed and decimated to at most `faces` triangles each, in the scan
    object's world coordinates. The scene is left as it was.

    Args:
        obj: a scan object.
        folder: where the files go.
        look: the look whose surfaces are written (default: the object's own).
        formats: any of `"glb"`, `"stl"`, `"obj"`.
        faces: the most triangles per mesh.
        progress: called with (done, total, name) as each surface is written.

    Returns:
        The files written.

    Examples:
        ```python
        api.export_meshes(obj, "meshes", formats=("stl",), faces=20_000)
        ```
    """
    job = meshes.MeshExport(obj, look or look_of(obj), os.fspath(folder), formats, faces)
    return job.run(progress)
