# SPDX-License-Identifier: GPL-3.0-or-later
"""What a look shows of a scan: the voxels its transfer function and levels make visible, as points in
object space (what the camera frames, not the scan's box).

Read from the scan's .vdb (its density grid, and its label ids for a look with label levels or hidden
labels) and evaluated with numpy as the material does, in outline: each voxel belongs to the first level
that takes it (label levels by their labels and ``density_from``, density levels by their thresholds), its
opacity is the transfer function's (or the level's own) times the level's opacity scale, and hidden labels
are clear. What only thins a level where it is (boundary enhancement, depth cueing, a cutaway, ghosting)
is left out: the subject's outline is what framing needs. Sparse specks (streaks, noise in the air) are
dropped: a voxel counts only where its block of ``BLOCK``³ voxels holds enough visible ones.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from typing import Any

import numpy as np

from ..io import label_maps
from ..io.scan_info import ScanInfo
from . import vdb_grids as vdb

THRESHOLD = 0.02  # extinction per mm above which a voxel shows (about 10% opacity over 5 mm of it)
BLOCK = 4  # voxels per side of the blocks sparse specks are judged in
MIN_SHARE = 0.1  # a block counts when at least this share of its voxels is visible
MAX_POINTS = 60_000  # points kept for the projection (an even subsample of the visible voxels)
DIRECTION_BLOCK = 128  # directions projected at once in ``outline`` (a block's products stay in the cache)
MAX_VOXELS = 4_000_000  # larger scans are read at every n-th voxel (framing needs no finer detail)
IDS_GRID = "label_ids"
_cache: OrderedDict = OrderedDict()


def opacity_key(look: Any) -> tuple:
    """What of a (placed) look decides which voxels show: a change of anything else keeps the points."""
    tf = look.transfer_function
    pts = tuple((p.density, p.opacity) for p in tf.points())
    levels = tuple(
        (lv.labels, lv.min_density, lv.density_from, lv.own_colour, lv.opacity, lv.opacity_scale) for lv in look.levels
    )
    return pts, float(tf.opacity_scale), levels, look.labels.hidden


def extinction(look: Any, density: np.ndarray, ids: np.ndarray | None, names: dict) -> np.ndarray:
    """Each voxel's extinction per mm under ``look`` (placed on the scan): the levels' opacities."""
    pts = look.transfer_function.points()
    tf = np.interp(density, [p.density for p in pts], [p.opacity for p in pts]).astype(np.float32)
    out = np.zeros(density.shape, np.float32)
    free = np.ones(density.shape, bool)
    hidden = label_maps.select(names, look.labels.hidden) if look.labels.hidden and ids is not None else set()
    for lv in look.levels:
        if lv.labels:
            if ids is None:
                continue
            mask = np.isin(ids, sorted(label_maps.select(names, lv.labels) - hidden))
            mask &= density >= lv.density_from
        else:
            mask = density >= lv.min_density
        mask &= free
        free &= ~mask
        out[mask] = (lv.opacity if lv.own_colour else tf[mask]) * lv.opacity_scale
    if hidden and ids is not None:  # (hidden is only set where there are label ids)
        out[np.isin(ids, sorted(hidden))] = 0.0
    return out * float(look.transfer_function.opacity_scale)


def _read(path: str, meta: dict, with_ids: bool) -> tuple:
    """(density, label ids or None, index -> object 4x4) of the .vdb at ``path``, arrays [z, y, x]."""
    ov = vdb.openvdb_module()
    shape = tuple(int(s) for s in meta["size"][::-1])
    grid = ov.read(os.fspath(path), "density")
    flip = bool(grid["npr_flip"]) if "npr_flip" in grid else False
    density = vdb.read_array(grid, shape, flip)
    ids = None
    if with_ids and IDS_GRID in {m["name"] for m in ov.readAllGridMetadata(os.fspath(path))}:
        g = ov.read(os.fspath(path), IDS_GRID)
        ids = vdb.read_array(g, shape, flip, np.int32)
    # array index [a, b, c] is the grid's (a, b, c), or (-a, b, c) where the grid was written flipped
    xf = grid.transform
    o = np.array(xf.indexToWorld((0, 0, 0)))
    cols = [np.array(xf.indexToWorld(tuple(float(i == k) for i in range(3)))) - o for k in range(3)]
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = -cols[0] if flip else cols[0], cols[1], cols[2], o
    return density, ids, m


def without_specks(mask: np.ndarray) -> np.ndarray:
    """``mask`` without the voxels of blocks where too few are set (specks)."""
    pad = [(0, -s % BLOCK) for s in mask.shape]
    m = np.pad(mask, pad)
    z, y, x = (s // BLOCK for s in m.shape)
    counts = m.reshape(z, BLOCK, y, BLOCK, x, BLOCK).sum(axis=(1, 3, 5))
    keep = np.repeat(np.repeat(np.repeat(counts >= MIN_SHARE * BLOCK**3, BLOCK, 0), BLOCK, 1), BLOCK, 2)
    return mask & keep[: mask.shape[0], : mask.shape[1], : mask.shape[2]]


def outline(pts: np.ndarray, count: int = 1500) -> np.ndarray:
    """The points of ``pts`` farthest out in ``count`` directions spread over the sphere: the vertices of
    (nearly) its convex hull, which hold every extreme of any view's image (a perspective image of a
    convex hull is the hull of the image)."""
    if len(pts) <= count:
        return pts
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    r, phi = np.sqrt(1 - z * z), np.pi * (1 + 5**0.5) * k
    dirs = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    centred = pts - pts.mean(axis=0)
    # a block of directions at a time, each a row: the whole points x directions matrix is hundreds of MB
    # (90 M products at the most), and numpy's argmax down its columns copies it; 20x faster, the same points
    far = [
        np.argmax(block @ centred.T, axis=1) for block in np.split(dirs, range(DIRECTION_BLOCK, count, DIRECTION_BLOCK))
    ]
    return pts[np.unique(np.concatenate(far))]


def visible_points(path: str, meta: dict, look: Any) -> np.ndarray:
    """Object-space points (N x 3) of the voxels ``look`` (placed on the scan of ``meta``) shows in the .vdb at
    ``path``; empty when it shows none. Cached per file and look (a turntable reads them once)."""
    try:
        stamp = os.stat(path).st_mtime_ns
    except OSError:
        return np.zeros((0, 3))
    key = (os.path.abspath(path), stamp, opacity_key(look))
    if key in _cache:
        _cache.move_to_end(key)
        return _cache[key]
    names = ScanInfo(meta).label_names
    with_ids = bool(names) and (any(lv.labels for lv in look.levels) or bool(look.labels.hidden))
    density, ids, index_to_object = _read(path, meta, with_ids)
    step = max(1, int(np.ceil((density.size / MAX_VOXELS) ** (1 / 3))))
    if step > 1:
        density = density[::step, ::step, ::step]
        ids = None if ids is None else ids[::step, ::step, ::step]
        index_to_object[:3, :3] *= step
    shown = without_specks(extinction(look, density, ids, names) >= THRESHOLD)
    idx = np.argwhere(shown)
    if len(idx) > MAX_POINTS:
        idx = idx[:: -(-len(idx) // MAX_POINTS)]
    pts = outline(idx.astype(np.float64) @ index_to_object[:3, :3].T + index_to_object[:3, 3])
    if len(pts):  # each voxel's corners: the subject reaches half a voxel beyond the centres
        half = 0.5 * index_to_object[:3, :3].T
        corners = np.array([a * half[0] + b * half[1] + c * half[2] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
        pts = (pts[:, None, :] + corners[None]).reshape(-1, 3)
    _cache[key] = pts
    while len(_cache) > 8:
        _cache.popitem(last=False)
    return pts
