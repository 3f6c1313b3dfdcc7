# SPDX-License-Identifier: GPL-3.0-or-later
"""Which surfaces a look shows on a scan, for its meshes (``meshes``): each visible density level's
isosurface, at the density where the transfer function makes the level show (where its opacity first
reaches half its most, on this scan), and each visible label's boundary in a label level, on its
membership grid (the label's mask smoothed about a voxel, 0.5 its boundary: ``volume.label_grids``, the
field the label levels render). Also the checks of what a mesh export is asked for."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import NprAnatomyError, OutputError
from ..io.label_maps import select
from ..io.scan_info import ScanInfo
from ..look.model import Look
from ..look.placement import placed
from ..scene.scan_object import grid_path, scan_meta
from ..siblings import filtered
from ..volume import label_grids
from ..volume import vdb_grids as vdb
from .line_art import level_colour

FORMATS = ("glb", "stl", "obj")
DEFAULT_FACES = 50_000
FACES_RANGE = (100, 10_000_000)
MIN_OPACITY = 1e-3  # a level whose opacity nowhere reaches this shows nothing: no mesh
MIN_THRESHOLD = 1e-3  # above the grids' background (0): a surface, not the grid's box
MEMBER_BOUNDARY = 0.5  # a label's surface on its membership grid


@dataclass(frozen=True)
class Surface:
    """One mesh to make: a level's isosurface or a label's boundary."""

    name: str  # of the mesh, its material and its files
    level: str  # the level it belongs to
    grid: str  # the grid it is an isosurface of
    threshold: float
    colour: tuple  # linear RGB
    channel: int = -1  # of a vector grid (three label memberships to a grid); -1: a float grid
    label: int = 0  # a label's id (0: a level's surface)


def level_threshold(look: Look, i: int) -> float:
    """Where level ``i`` of ``look`` (placed on the scan) starts to show: the lowest density of its range
    at which its opacity reaches half its most there (its own opacity: the level's threshold); 0 when the
    level shows nothing (no opacity anywhere in its range)."""
    lv = look.levels[i]
    lo, hi = filtered.level_range(look.levels, i)
    if lv.own_colour:
        return max(lo, MIN_THRESHOLD) if lv.opacity * lv.opacity_scale >= MIN_OPACITY else 0.0
    d = np.linspace(lo, hi, 257)
    pts = look.transfer_function.points()
    op = np.interp(d, [p.density for p in pts], [p.opacity for p in pts]) * lv.opacity_scale
    if op.max() < MIN_OPACITY:
        return 0.0
    k = int(np.argmax(op >= 0.5 * op.max()))
    if k == 0:
        return max(lo, MIN_THRESHOLD)
    # between samples k-1 and k, where the opacity crosses half its most
    a, b = op[k - 1], op[k]
    t = (0.5 * op.max() - a) / (b - a) if b > a else 1.0
    return max(float(d[k - 1] + t * (d[k] - d[k - 1])), MIN_THRESHOLD)


def _present_labels(obj: Any, meta: dict) -> set:
    """The label ids that have voxels in the scan object's label grid."""
    ov = vdb.openvdb_module()
    grid = ov.read(grid_path(obj), label_grids.IDS_GRID)
    shape = tuple(int(s) for s in meta["size"][::-1])
    flip = bool(grid["npr_flip"]) if "npr_flip" in grid else False
    ids = vdb.read_array(grid, shape, flip, np.int32)
    del grid
    return set(int(i) for i in np.unique(ids)) - {0}


def surfaces(obj: Any, look: Look) -> list[Surface]:
    """The surfaces ``look`` shows on the scan object ``obj``: each visible density level's, and each
    visible label's of its label levels (hidden labels and labels without voxels left out).
    NprAnatomyError naming the look's levels when none shows anything."""
    meta = scan_meta(obj)
    look = placed(look, meta, obj.name)
    info = ScanInfo(meta)
    names, colours = info.label_names, info.label_colours
    hidden = select(names, look.labels.hidden) if look.labels.hidden and names else set()
    present = _present_labels(obj, meta) if names and any(lv.labels for lv in look.levels) else set()
    grids = {g.name for g in obj.data.grids}
    out, label_ids = [], []
    for i, lv in enumerate(look.levels):
        threshold = level_threshold(look, i)
        if threshold <= 0.0:
            continue
        colour = level_colour(look, i)
        if not lv.labels:
            grid = "density_filtered" if lv.filtered and "density_filtered" in grids else "density"
            out.append(Surface(lv.name, lv.name, grid, threshold, colour))
            continue
        for lid in sorted(select(names, lv.labels) & present - hidden - set(label_ids)):
            label_ids.append(lid)
            out.append(
                Surface(
                    names.get(lid, f"label {lid}"),
                    lv.name,
                    "",
                    MEMBER_BOUNDARY,
                    tuple(colours.get(lid, colour))[:3],
                    label=lid,
                )
            )
    if not out:
        shown = ", ".join(lv.name for lv in look.levels)
        raise NprAnatomyError(
            f"{obj.name}: no level of the look shows anything (levels {shown}: no opacity, or "
            "their labels hidden or not in the segmentation): no surface to make a mesh of"
        )
    return _named_apart(_with_label_grids(out, label_ids))


def _with_label_grids(out: list, label_ids: list) -> list:
    """The label surfaces with the grid and channel of their membership (``label_grids.layout``)."""
    if not label_ids:
        return out
    _, where = label_grids.layout(label_roles(label_ids))
    return [
        s
        if not s.label
        else Surface(
            s.name, s.level, where[("mesh", s.label)][0], s.threshold, s.colour, where[("mesh", s.label)][1], s.label
        )
        for s in out
    ]


def label_roles(label_ids: list) -> dict:
    return {("mesh", lid): label_grids.Slot("member", (lid,)) for lid in label_ids}


def _named_apart(out: list) -> list:
    """Surfaces whose file names differ: a density level named like a label gets its level's name added."""
    seen: set = set()
    result = []
    for s in out:
        name = s.name
        while file_stem(name).lower() in seen:
            name = f"{name} ({s.level})" if s.name == name else f"{name}_"
        seen.add(file_stem(name).lower())
        result.append(
            s if name == s.name else Surface(name, s.level, s.grid, s.threshold, s.colour, s.channel, s.label)
        )
    return result


def parse_formats(text: str | tuple | list) -> tuple:
    """The formats of ``--format glb,stl`` (or a list): each one of FORMATS; NprAnatomyError otherwise."""
    parts = [p.strip().lower().lstrip(".") for p in (text.split(",") if isinstance(text, str) else text)]
    parts = [p for p in parts if p]
    bad = [p for p in parts if p not in FORMATS]
    if bad or not parts:
        raise NprAnatomyError(
            f"mesh format {', '.join(bad) or '(none)'}: expected one or more of {', '.join(FORMATS)}, comma separated"
        )
    return tuple(dict.fromkeys(parts))


def check_faces(faces: int) -> int:
    lo, hi = FACES_RANGE
    if not lo <= int(faces) <= hi:
        raise NprAnatomyError(f"mesh faces {faces}: expected {lo} to {hi} triangles per mesh")
    return int(faces)


def check_folder(folder: str) -> str:
    """The output folder, absolute; OutputError naming it when it cannot be written (made only when the
    first mesh is written: ``make_folder``, so a refused export leaves no empty folder)."""
    folder = os.path.abspath(os.path.expanduser(os.fspath(folder)))
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise OutputError(f"cannot write meshes into {folder}: it is a file, not a folder")
    probe = folder
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise OutputError(f"cannot write meshes into {folder}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write meshes into {folder}: folder {probe} is not writable")
    return folder


def make_folder(folder: str) -> str:
    """``folder`` made if missing; OutputError naming it when the system refuses."""
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot write meshes into {folder}: {(exc.strerror or str(exc)).lower()}") from None
    return folder


def file_stem(name: str) -> str:
    """A surface's name as a file name: what is not a letter, digit, ``-`` or ``_`` becomes ``_``."""
    return re.sub(r"[^\w\-]", "_", name, flags=re.ASCII) or "_"
