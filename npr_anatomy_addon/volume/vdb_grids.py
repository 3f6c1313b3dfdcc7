# SPDX-License-Identifier: GPL-3.0-or-later
"""Normalised volume (numpy) -> OpenVDB grids in a .vdb file. Third step of the flow.

Uses the ``openvdb`` module that ships inside Blender (and the ``bpy`` wheel). Grids:
``density`` (float), ``normal`` (vec3, saved as half floats: the outward normal times the normalised
gradient magnitude, ``volume``), and with a 3D filter at import ``density_filtered`` (float) and
``normal_filtered`` (vec3, half), with a label map ``label_ids`` (int, never read by a material:
``label_grids`` derives what looks read).
Voxels equal to the background (exactly 0) are inactive, which is what makes the file sparse.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable

import numpy as np

_LEAF = 8  # z-slices of one row of OpenVDB leaf nodes
FILL_VOXELS = 1 << 20  # voxels per copyFromArray call at most for two rows of leaf nodes in one (else one row)
GRID_NAMES = ("density", "normal", "density_filtered", "normal_filtered", "label_ids")
WHOLE_SLICES = 0.75  # a tissue box covering this share of each slice: grids built from whole slices


def openvdb_module() -> Any:
    # openvdb comes with Blender: imported when grids are made (this module also runs in the writer
    # process, a plain Python without the package, and in pure code that only plans the grids)
    try:
        import openvdb  # inside Blender  # pyright: ignore[reportMissingImports]  (bpy's, no stubs)
    except ImportError:
        import bpy  # the bpy wheel ships openvdb off sys.path: bpy exposes it

        bpy.utils.expose_bundled_modules()
        import openvdb  # now on sys.path  # pyright: ignore[reportMissingImports]  (no stubs)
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
    return [list(sign * m[:3, 2]) + [0.0], list(m[:3, 1]) + [0.0], list(m[:3, 0]) + [0.0], list(m[:3, 3]) + [1.0]]


def new_grid(name: str, vector: bool, ints: bool, transform: Any, flip: bool, half: bool = False) -> Any:
    """An empty grid named ``name``: Vec3SGrid (``vector``), Int32Grid (``ints``) or FloatGrid."""
    vdb = openvdb_module()
    g = (vdb.Vec3SGrid if vector else vdb.Int32Grid if ints else vdb.FloatGrid)()
    g.name = name
    g.transform = transform
    g.saveFloatAsHalf = half
    if flip:
        g["npr_flip"] = True  # how to read it back (read_array)
    return g


def finished_normals(vectors: np.ndarray, factor: float) -> np.ndarray:
    """In place: float32 [..., 3] gradient vectors times ``factor``, each at most 1 long (0 stays 0): the
    normal grid's values from the gradients a scan of several slabs keeps until all are known
    (``volume.VolumeGrids.normal_factor``)."""
    mag = np.sqrt(np.einsum("...i,...i->...", vectors, vectors))
    inv = np.zeros(mag.shape, np.float32)
    np.divide(np.float32(1.0), mag, out=inv, where=mag > 0)
    np.minimum(inv, np.float32(factor), out=inv)
    vectors *= inv[..., None]
    return vectors


def _slab_starts(n: int, z0: int, flip: bool, slice_voxels: int) -> list:
    """Where the slabs of rows 0..n-1 of an array whose row 0 is grid row ``z0`` start: every slab whole rows of
    the grid's leaf nodes (8 indices along i), so that each leaf is filled by one copyFromArray (a leaf filled
    from two calls costs a third more); two rows where they hold at most FILL_VOXELS (``slice_voxels``: a
    slice's voxels), else one: fewer, bigger calls keep OpenVDB's threads busier (a 256 x 256 scan's normals
    fill in a quarter less time with two rows than with one; more rows gain nothing, and a writer's progress
    comes after each call). Row z is index i = z (flipped: -z); a leaf holds i = 8m .. 8m + 7."""
    rows = 2 * _LEAF if 2 * _LEAF * slice_voxels <= FILL_VOXELS else _LEAF
    phase = 1 if flip else 0  # flipped, a leaf's rows are z = -8m - 7 .. -8m: it starts where z % 8 == 1
    first = (phase - z0) % _LEAF  # the rows before the first whole row of leaves
    return [0, *range(first or rows, n, rows)]


def fill_grid(
    grid: Any, array: np.ndarray, flip: bool, origin: tuple = (0, 0, 0), factor: float | None = None, report: Any = None
) -> None:
    """Copy ``array`` ([z, y, x] or [z, y, x, 3], any numeric type) into ``grid``, rows of leaf nodes at a time,
    its element (0, 0, 0) at the grid's (z, y, x) ``origin`` (a part of a bigger array, or one padded beyond
    the scan). ``factor``: gradients to finish into normals (:func:`finished_normals`); ``report(fraction)``
    after each slab."""
    ints = array.dtype.kind in "iu"
    tol = (0.0, 0.0, 0.0) if array.ndim == 4 else 0 if ints else 0.0
    n, (z0, y0, x0) = array.shape[0], origin
    starts = _slab_starts(n, z0, flip, int(np.prod(array.shape[1:3])))
    for a, b in zip(starts, starts[1:] + [n]):
        # flipped, rows a..b-1 go to i = -(z0 + b - 1) .. -(z0 + a), in that order
        data = np.ascontiguousarray(array[a:b][::-1] if flip else array[a:b], dtype=np.int32 if ints else np.float32)
        if factor is not None:
            if np.may_share_memory(data, array):  # finished in place: never in the caller's array
                data = data.copy()
            finished_normals(data, factor)
        grid.copyFromArray(data, ijk=(-(z0 + b - 1) if flip else z0 + a, y0, x0), tolerance=tol)
        if report is not None:
            report(b / n)


def array_grid(
    name: str,
    array: np.ndarray,
    transform: Any,
    flip: bool,
    half: bool = False,
    progress=None,
    done: float = 0.0,
    share: float = 1.0,
    offset: int = 0,
) -> Any:
    """A grid named ``name`` holding ``array`` ([z, y, x] or [z, y, x, 3]; ints make an Int32Grid), its
    first element at index ``offset`` on every axis (a negative offset: an array padded beyond the scan)."""
    g = new_grid(name, array.ndim == 4, array.dtype.kind in "iu", transform, flip, half)
    fill_grid(g, array, flip, (offset,) * 3, report=_reporter(progress, done, share))
    return g


def _reporter(progress, done: float, share: float) -> Any:
    """``report(fraction)`` for :func:`fill_grid`: ``progress`` from ``done`` to ``done + share``, and a check
    for cancelling (None without a progress)."""
    if progress is None:
        return None

    def report(fraction):
        progress.update(done + share * fraction)
        progress.check()

    return report


def read_array(grid: Any, shape: tuple, flip: bool, dtype: Any = np.float32) -> np.ndarray:
    """A grid written by :func:`array_grid` back as a [z, y, x] numpy array of ``shape``."""
    out = np.zeros(shape, dtype=dtype)
    if flip:
        grid.copyToArray(out, ijk=(-(shape[0] - 1), 0, 0))
        return np.ascontiguousarray(out[::-1])
    grid.copyToArray(out, ijk=(0, 0, 0))
    return out


def read_active(path: str) -> tuple[dict, dict]:
    """Every grid of the .vdb at ``path`` as a float32 array over its active voxels' box, in index
    order: ``({name: (array, active voxel count, box start (i, j, k), world position of index 0)},
    file metadata)``. For comparing files (tests, ``tools/compare_grids.py``)."""
    grids, meta = openvdb_module().readAll(os.fspath(path))
    out = {}
    for g in grids:
        lo, hi = g.evalActiveVoxelBoundingBox()
        shape = tuple(b - a + 1 for a, b in zip(lo, hi)) + ((3,) if g.valueTypeName == "vec3s" else ())
        a = np.zeros(shape, np.float32)
        g.copyToArray(a, ijk=lo)
        out[g.name] = (a, int(g.activeVoxelCount()), tuple(lo), tuple(g.transform.indexToWorld((0, 0, 0))))
    del grids  # drop the nanobind objects now (avoids leak warnings at exit)
    return out, dict(meta)


def write_grids(path: str, grids: list, metadata: dict) -> str:
    """Write grids to ``path`` atomically (a temporary name in the same folder, then renamed): the
    file appears only when complete, so a cancelled or failed import leaves no half-written cache entry."""
    vdb = openvdb_module()
    path = os.fspath(path)
    from ..core.files import replaced_atomically  # here: vdb_writer_process loads this module without its package

    with replaced_atomically(path, ".vdb") as tmp:
        vdb.write(tmp, grids=grids, metadata=metadata)
    return path


def write_vdb(
    path: str,
    grids: Any,
    metadata: dict | Callable[[], dict] | None = None,
    progress: Any = None,
    built: dict | None = None,
) -> str:
    """Write ``grids`` (a :class:`~.volume.VolumeGrids`) to ``path`` atomically, in this process; returns the path.
    The arrays of ``grids`` are consumed (set to None), each as soon as its grid holds it. ``metadata``: the
    file's, or the function that gives it, called once the grids are built (what is computed meanwhile).
    ``built``: grids already built (:func:`built_grid`) by name, written here with the others (emptied).

    ``openvdb.write`` holds Python's GIL for the whole write: an import beside a UI writes through
    ``grid_writer`` (a child process) instead; scripts, the command line and batch workers write here."""
    flip = needs_flip(grids.index_to_object)
    parts = grid_parts(grids)
    path = os.fspath(path)
    vdb = openvdb_module()
    xform = vdb.createLinearTransform(vdb_transform_rows(grids.index_to_object))
    out = []
    try:
        for k, (array, spec) in enumerate(parts):
            g = (built or {}).pop(spec["name"], None)
            if g is None:
                g = new_grid(spec["name"], array.ndim == 4, array.dtype.kind in "iu", xform, flip, spec["half"])
                fill_grid(
                    g,
                    array,
                    flip,
                    spec["origin"],
                    spec["factor"],
                    _reporter(progress, k / (len(parts) + 1.0), 1 / (len(parts) + 1.0)),
                )
            out.append(g)
            del array, g
            parts[k] = None
            setattr(grids, spec["name"], None)  # in its grid now: its memory goes before the next grid's
        write_grids(path, out, file_metadata(metadata))
    finally:
        del out, xform  # drop the nanobind objects now (avoids leak warnings at exit)
    for n in GRID_NAMES:
        setattr(grids, n, None)
    if progress is not None:
        progress.update(1.0)
    return path


def file_metadata(metadata: dict | Callable[[], dict] | None) -> dict:
    """The .vdb file's own metadata: the import's (:func:`write_vdb`'s ``metadata``) as one JSON string."""
    return {"npr_anatomy": json.dumps((metadata() if callable(metadata) else metadata) or {}, sort_keys=True)}


def grid_parts(grids: Any) -> list:
    """``(array, spec)`` of each grid to write (:func:`grid_part`)."""
    box = getattr(grids, "tissue_index_box", None)
    factor = getattr(grids, "normal_factor", None)
    return [
        grid_part(n, array, box, factor if n == "normal" else None)
        for n in GRID_NAMES
        if (array := getattr(grids, n, None)) is not None
    ]


def grid_part(name: str, array: np.ndarray, box: tuple | None, factor: float | None = None) -> tuple:
    """``(part, spec)``: the part of grid ``name``'s array that can hold values (the density and normal grids:
    the tissue ``box``, ITK index (x, y, z) min/max, 0 and so inactive beyond it; the label ids: all) and
    ``{"name", "half", "origin" (the part's first element in the grid, z, y, x), "factor" (normals to
    finish, or None)}``."""
    spec = {"name": name, "half": name.startswith("normal"), "origin": [0, 0, 0], "factor": None}
    spec["factor"] = None if factor is None else float(factor)
    if name == "label_ids" or box is None:  # labels may lie in air (lungs, airways)
        return array, spec
    (x0, y0, z0), (x1, y1, z1) = box
    ny, nx = array.shape[1:3]
    if (y1 + 1 - y0) * (x1 + 1 - x0) >= WHOLE_SLICES * ny * nx:
        # most of every slice: whole slices, contiguous, are copied into the grid as they are (a crop of them
        # costs a copy of its own, more than the grid saves on the few voxels left out: 0 and inactive anyway)
        y0, x0, y1, x1 = 0, 0, ny - 1, nx - 1
    spec["origin"] = [z0, y0, x0]
    return array[z0 : z1 + 1, y0 : y1 + 1, x0 : x1 + 1], spec


def built_grid(name: str, array: np.ndarray, box: tuple | None, index_to_object: np.ndarray) -> Any:
    """The grid :func:`write_vdb` builds from ``array``, the final values of grid ``name`` (not normals to
    finish), built now: for its ``built``, when the array is final before the others are."""
    part, spec = grid_part(name, array, box)
    flip = needs_flip(index_to_object)
    xform = openvdb_module().createLinearTransform(vdb_transform_rows(index_to_object))
    g = new_grid(name, part.ndim == 4, part.dtype.kind in "iu", xform, flip, spec["half"])
    fill_grid(g, part, flip, spec["origin"])
    return g


def read_vdb_metadata(path: str) -> dict:
    vdb = openvdb_module()
    meta = vdb.readMetadata(os.fspath(path))
    return json.loads(meta.get("npr_anatomy", "{}")) if "npr_anatomy" in meta else {}
