# SPDX-License-Identifier: GPL-3.0-or-later
"""Normalised volume (numpy) -> OpenVDB grids in a .vdb file. Third step of the flow.

Uses the ``openvdb`` module that ships inside Blender (and the ``bpy`` wheel). Grids:
``density`` (float), ``normal`` (vec3, saved as half floats), ``gradient`` (float, half), and with a
3D filter at import ``density_filtered`` (float) and ``normal_filtered`` (vec3, half).
Voxels equal to the background (exactly 0) are inactive, which is what makes the file sparse.
"""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any, Callable

import numpy as np

_SLAB = 8  # z-slices per copyFromArray call: keeps the GIL free often enough for Blender's UI


def openvdb_module() -> Any:
    try:
        import openvdb  # inside Blender
    except ImportError:
        import bpy

        bpy.utils.expose_bundled_modules()   # the bpy wheel ships it off sys.path
        import openvdb
    return openvdb


def needs_flip(index_to_object: np.ndarray) -> bool:
    """True when indexing the grid like numpy ``[z, y, x]`` would give a mirrored (det < 0) transform.

    Blender renders nothing for grids with a mirrored index-to-world transform, so then the grid's
    first index runs the other way: i = -z.
    """
    m = np.asarray(index_to_object, dtype=np.float64)[:3, :3]
    return float(np.linalg.det(m[:, [2, 1, 0]])) < 0.0


def vdb_transform_rows(index_to_object: np.ndarray) -> list[list[float]]:
    """OpenVDB's row-vector matrix for grids indexed like numpy arrays: (i, j, k) = (+-z, y, x).

    ``index_to_object`` maps ITK index (x, y, z) with column vectors. The grid's transform always
    has a positive determinant (see :func:`needs_flip`).
    """
    m = np.asarray(index_to_object, dtype=np.float64)
    sign = -1.0 if needs_flip(m) else 1.0
    return [list(sign * m[:3, 2]) + [0.0], list(m[:3, 1]) + [0.0], list(m[:3, 0]) + [0.0],
            list(m[:3, 3]) + [1.0]]


def _fill(grid, array, flip: bool, progress=None, done=0.0, share=1.0):
    n = array.shape[0]
    tol = (0.0, 0.0, 0.0) if array.ndim == 4 else 0.0
    for z0 in range(0, n, _SLAB):
        z1 = min(n, z0 + _SLAB)
        if flip:   # slab z0..z1-1 goes to i = -(z1-1) .. -z0, in that order
            slab = np.ascontiguousarray(array[z0:z1][::-1], dtype=np.float32)
            start = -(z1 - 1)
        else:
            slab = np.ascontiguousarray(array[z0:z1], dtype=np.float32)
            start = z0
        grid.copyFromArray(slab, ijk=(start, 0, 0), tolerance=tol)
        if progress is not None:
            progress.update(done + share * min(1.0, (z0 + _SLAB) / n))
            progress.check()


def write_vdb(path: str, grids: Any, metadata: dict | None = None, progress: Callable | None = None) -> str:
    """Write ``grids`` (a :class:`~.volume.VolumeGrids`) to ``path`` atomically; returns the path.

    The file appears only when complete (written to a temporary name in the same folder, then
    renamed), so a cancelled or failed import never leaves a half-written cache entry.
    """
    vdb = openvdb_module()
    path = os.fspath(path)
    xform = vdb.createLinearTransform(vdb_transform_rows(grids.index_to_object))
    flip = needs_flip(grids.index_to_object)
    out = []
    specs = [("density", vdb.FloatGrid, grids.density, False),
             ("normal", vdb.Vec3SGrid, grids.normal, True),
             ("gradient", vdb.FloatGrid, grids.gradient, True)]
    if getattr(grids, "density_filtered", None) is not None:
        specs.append(("density_filtered", vdb.FloatGrid, grids.density_filtered, False))
    if getattr(grids, "normal_filtered", None) is not None:
        specs.append(("normal_filtered", vdb.Vec3SGrid, grids.normal_filtered, True))
    for k, (name, cls, array, half) in enumerate(specs):
        g = cls()
        g.name = name
        g.transform = xform
        g.saveFloatAsHalf = half
        _fill(g, array, flip, progress, k / (len(specs) + 1.0), 1 / (len(specs) + 1.0))
        out.append(g)
    meta = {"npr_anatomy": json.dumps(metadata or {}, sort_keys=True)}
    folder = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".vdb", dir=folder)
    os.close(fd)
    try:
        vdb.write(tmp, grids=out, metadata=meta)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    finally:
        del out, g, xform   # drop the nanobind objects now (avoids leak warnings at exit)
    if progress is not None:
        progress.update(1.0)
    return path


def read_vdb_metadata(path: str) -> dict:
    vdb = openvdb_module()
    meta = vdb.readMetadata(os.fspath(path))
    return json.loads(meta.get("npr_anatomy", "{}")) if "npr_anatomy" in meta else {}
