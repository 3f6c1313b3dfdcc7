# SPDX-License-Identifier: GPL-3.0-or-later
"""Grids of label levels: smoothed memberships of label sets, three to a vec3 grid.

A label id cannot be sampled by the renderers (they interpolate every grid linearly, so between ids
5 and 9 they would read 7), and each grid read costs the same per sample in Cycles however sparse it
is (measured: 41 per-label grids made a render 24x slower). So the shader never sees the ids: the
import stores them once (``label_ids``, an int grid in the scan's .vdb, never read by a material), and
what a look needs is derived from them:

- each label level's labels: a membership, the label set's mask smoothed with a Gaussian of about a
  voxel (so level boundaries are smooth surfaces, not voxel stair-steps; 0.5 is the boundary);
- the hidden labels (``Look.labels.hidden``): the same, and the material makes those voxels clear;
- ghosting: how near a sample is to the focus labels: 1 up to ``ghost_radius`` mm from them, fading to 0
  at 1.5 radii (a distance map, SimpleITK).

These "slots" go three to a vec3 grid (``labels_<key>_<n>``), so a look with two label levels and
hidden labels reads one grid more than a density look. The grids live in a derived .vdb beside the
scan's (the scan's grids plus these), named by the slots, so switching between looks reuses them.

The same derived file carries the other per-look fields computed from the scan's grids: the six
components of the isosurfaces' curvature tensor (``curvature``), slots of kind "curvature", for
contours of a width in pixels, and the depth below the body's surface (``surface_depth``), a slot of
kind "depth", for levels with a ``min_depth``.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import CacheError, ScanError
from ..io import label_maps
from ..io.headers import itk
from ..io.scan_info import ScanInfo
from ..siblings import schema
from . import curvature, surface_depth
from . import vdb_grids as vdb

LookError = schema.LookError
IDS_GRID = "label_ids"
VERSION = 2  # of how the fields are computed: part of the derived files' names
MEMBER_SIGMA = 0.8  # voxels: the membership's smoothing (a smooth surface, no stair-steps)
EPS = 1e-3  # memberships below this are inactive voxels (the grids stay sparse)
PAD = 2  # voxels the label grids reach beyond the scan (see write_derived_grids)
FROM_DENSITY = ("curvature", "depth")  # slot kinds computed from the scan's density, not its label ids


@dataclass(frozen=True)
class Slot:
    kind: str  # "member" (a level's labels, hidden labels), "ghost" (near the focus), "curvature",
    #                         "depth" (below the body's surface)
    ids: tuple  # the label ids (0 = unlabelled); curvature: (the tensor component's index,)
    sigma_mm: float = 0.0  # ghost: the radius, in mm; curvature: the smoothing, in voxels


def _ids(names: dict, spec: str, where: str, scan: str) -> tuple:
    ids = label_maps.select(names, spec)
    if not ids:
        known = ", ".join(sorted(names.values())[:8]) + (", ..." if len(names) > 8 else "")
        raise LookError(f"{where}: {spec!r} names no label of {scan}'s label map (its labels: {known})")
    return tuple(sorted(ids))


def needs_labels(look: Any) -> bool:
    return any(lv.labels for lv in look.levels) or bool(look.labels.hidden)


def needs_depth(look: Any) -> bool:
    return any(lv.min_depth > 0 for lv in look.levels[:-1])


def slots(look: Any, meta: dict, scan: str = "") -> dict:
    """What the look reads from derived grids: role -> Slot, roles ``("level", i)``, "hidden", "ghost",
    ``("curvature", k)``, "depth" ({} for a look without labels, width-controlled contours or a level's
    minimum depth). LookError naming the level when the scan has no label map or a level's labels name
    none of its labels."""
    out: dict[Any, Slot] = {}
    if curvature.needed(look):
        sigma = max(curvature.MIN_SIGMA, float((meta.get("settings") or {}).get("smoothing", 1.0)))
        out = {("curvature", k): Slot("curvature", (k,), sigma) for k in range(len(curvature.COMPONENTS))}
    if needs_depth(look):
        out["depth"] = Slot("depth", ())
    return {**out, **_label_slots(look, meta, scan)} if needs_labels(look) else out


def _label_slots(look: Any, meta: dict, scan: str) -> dict:
    scan = scan or meta.get("name", "the scan")
    names = ScanInfo(meta).label_names
    if not names:
        first = next((f"levels[{lv.name}].labels" for lv in look.levels if lv.labels), "labels.hidden")
        raise LookError(
            f"{first}: {scan} has no label map: import it with its segmentation (Import dialog: Label "
            "map; command line: --labels FILE)"
        )
    out = {}
    hidden = label_maps.select(names, look.labels.hidden) if look.labels.hidden else set()
    for i, lv in enumerate(look.levels):
        if lv.labels:
            # without the hidden labels: where a hidden label's field and its level's fell off together,
            # (1 - smoothstep) x smoothstep would leave a thin shell of it drawn (measured: 15% of a
            # hidden liver's pixels)
            ids = set(_ids(names, lv.labels, f"levels[{lv.name}].labels", scan)) - hidden
            out[("level", i)] = Slot("member", tuple(sorted(ids)))
    if hidden:  # hiding a label this segmentation lacks hides nothing
        out["hidden"] = Slot("member", tuple(sorted(hidden)))
    focus = out.get(("level", 0))
    if look.labels.ghosting > 0.0 and focus is not None:
        out["ghost"] = Slot("ghost", focus.ids, float(look.labels.ghost_radius))
    return out


def layout(roles: dict) -> tuple[str, dict]:
    """(key, role -> (grid name, channel)): the distinct slots in a fixed order, three per grid."""
    distinct = sorted(set(roles.values()), key=lambda s: (s.kind, s.ids, s.sigma_mm))
    text = json.dumps([VERSION] + [[s.kind, s.ids, s.sigma_mm] for s in distinct])
    key = hashlib.sha1(text.encode()).hexdigest()[:10]
    index = {s: k for k, s in enumerate(distinct)}
    return key, {role: (f"labels_{key}_{index[s] // 3}", index[s] % 3) for role, s in roles.items()}


def grid_slots(roles: dict, where: dict) -> dict:
    """grid name -> its (up to) three slots, in channel order (``where``: from :func:`layout`)."""
    out: dict = {}
    for role, (grid, ch) in sorted(where.items(), key=lambda kv: kv[1]):
        out.setdefault(grid, {})[ch] = roles[role]
    return {g: [chans[c] for c in sorted(chans)] for g, chans in out.items()}


# --------------------------------------------------------------------------------------------
# Computing the memberships (numpy + SimpleITK)
# --------------------------------------------------------------------------------------------


def membership(ids: np.ndarray, slot: Slot, spacing: tuple) -> np.ndarray:
    """A slot's field on the label grid ``ids`` ([z, y, x]), float32 in 0..1; ``spacing`` (x, y, z) mm."""
    sitk = itk()
    mask = np.isin(ids, np.asarray(slot.ids, dtype=ids.dtype))
    out = np.zeros(ids.shape, np.float32)
    if not mask.any():
        return out
    if slot.kind == "ghost":
        reach = 1.5 * slot.sigma_mm
        margin = [int(np.ceil(reach / s)) + 1 for s in spacing[::-1]]
    else:
        margin = [3, 3, 3]
    # only the mask's bounding box (plus the field's reach): the cost follows the structure
    idx = [np.nonzero(mask.any(axis=ax))[0] for ax in ((1, 2), (0, 2), (0, 1))]
    box = tuple(slice(max(0, a[0] - d), min(n, a[-1] + d + 1)) for a, d, n in zip(idx, margin, ids.shape))
    # padded with the edge values: a label that reaches the scan's edge stays whole up to it
    pad = [(max(0, d - b.start), max(0, d - (n - b.stop))) for b, d, n in zip(box, margin, ids.shape)]
    img = sitk.GetImageFromArray(np.pad(mask[box].astype(np.uint8), pad, mode="edge"))
    img.SetSpacing(tuple(float(s) for s in spacing))
    if slot.kind == "ghost":  # 1 in the focus and up to the radius, fading to 0 at 1.5 radii
        dist = sitk.SignedMaurerDistanceMap(img, insideIsPositive=False, squaredDistance=False, useImageSpacing=True)
        field = np.clip((reach - sitk.GetArrayFromImage(dist)) / (reach - slot.sigma_mm), 0.0, 1.0)
    else:
        field = sitk.GetArrayFromImage(
            sitk.SmoothingRecursiveGaussian(sitk.Cast(img, sitk.sitkFloat32), [MEMBER_SIGMA * s for s in spacing])
        )
    field = field[tuple(slice(a, field.shape[k] - b) for k, (a, b) in enumerate(pad))]
    field[field < EPS] = 0.0
    out[box] = np.clip(field, 0.0, 1.0)
    return out


def packed(ids: np.ndarray | None, chans: list, spacing: tuple, derived: Any = None) -> np.ndarray:
    """Up to three slots as one [z, y, x, 3] array (unused channels 0); ``derived(slot)``: the field of a
    slot computed from the scan's density (curvature, depth; computed once, by the caller)."""
    out = None
    for c, slot in enumerate(chans):
        if slot.kind in FROM_DENSITY:
            field = derived(slot)
        else:
            assert ids is not None, "a label slot needs the scan's label ids"
            field = membership(ids, slot, spacing)
        if out is None:
            out = np.zeros(field.shape + (3,), np.float32)
        out[..., c] = field
    assert out is not None, "packed() needs at least one slot"
    return out


# --------------------------------------------------------------------------------------------
# The derived .vdb
# --------------------------------------------------------------------------------------------

_DERIVED = re.compile(r"-L[0-9a-f]{10}$")


def _flipped(grid: Any) -> bool:
    return bool(grid["npr_flip"]) if "npr_flip" in grid else False


def derived_path(src: str, key: str) -> str:
    """The .vdb of the scan's grids plus a look's label grids, beside the scan's own."""
    stem = _DERIVED.sub("", os.path.splitext(os.fspath(src))[0])
    return f"{stem}-L{key}.vdb"


def write_derived_grids(src: str, roles: dict, meta: dict) -> str:
    """A .vdb holding the grids of ``src`` and the label grids ``roles`` needs (``src`` itself if it has
    them; else a derived file, written once and reused). ScanError naming the file when ``src`` has no
    label ids (not imported with a label map)."""
    key, where = layout(roles)
    grids_needed = grid_slots(roles, where)
    if not grids_needed:
        return src
    out = derived_path(src, key)
    found = _holding(src, out, set(grids_needed))
    if found:
        return found
    grids, file_meta = vdb.openvdb_module().readAll(os.fspath(src))
    keep = [g for g in grids if not g.name.startswith("labels_")] + _label_grids(src, grids, grids_needed, meta)
    try:
        vdb.write_grids(out, keep, dict(file_meta))
    except OSError as exc:
        raise CacheError(
            f"{out}: the derived grids (labels, curvature, depth) cannot be written "
            f"({exc.strerror or exc}); choose a writable cache folder in the add-on preferences "
            "(or pass --cache-dir)"
        ) from None
    return out


def _holding(src: str, out: str, names: set) -> str | None:
    """``src`` when it holds the grids ``names``, else the derived file ``out`` when it exists and does
    (an unreadable one is written again); None when neither does."""
    ov = vdb.openvdb_module()
    if names <= {m["name"] for m in ov.readAllGridMetadata(os.fspath(src))}:
        return src
    if os.path.isfile(out):
        try:
            if names <= {m["name"] for m in ov.readAllGridMetadata(out)}:
                return out
        except (OSError, RuntimeError, ValueError):
            pass  # unreadable: write it again
    return None


def _label_grids(src: str, grids: list, grids_needed: dict, meta: dict) -> list:
    """The packed label grids ``grids_needed`` names, from the scan's grids ``grids`` (its label ids, its
    density for curvature and depth)."""
    by_name = {g.name: g for g in grids}
    shape = tuple(int(s) for s in meta["size"][::-1])
    kinds_needed = {s.kind for chans in grids_needed.values() for s in chans}
    ids = None
    if kinds_needed - set(FROM_DENSITY):
        if IDS_GRID not in by_name:
            raise ScanError(src, "has no label ids: re-import the scan with its label map")
        ids = vdb.read_array(by_name[IDS_GRID], shape, _flipped(by_name[IDS_GRID]), np.int32)
    dens = by_name["density"]
    flip, transform = _flipped(dens), dens.transform
    spacing = tuple(float(s) for s in meta["spacing"])
    cache: dict = {}

    def density():
        if "d" not in cache:
            cache["d"] = vdb.read_array(dens, shape, flip)
        return cache["d"]

    def derived(slot):
        if slot.kind == "depth":
            air = float((meta.get("settings") or {}).get("air_threshold", 0.1))
            return surface_depth.depth_below_surface(density(), spacing, air)
        if "t" not in cache:
            cache["t"] = curvature.tensor(density(), curvature.index_jacobian(transform, flip), slot.sigma_mm)
        return cache["t"][..., slot.ids[0]]

    out = []
    for name, chans in grids_needed.items():
        # two voxels beyond the scan on every side, as at its edge: the renderers interpolate a grid's last
        # voxel with the empty space beyond, which would let hidden labels show at the scan's faces
        array = np.pad(packed(ids, chans, spacing, derived), [(PAD, PAD)] * 3 + [(0, 0)], mode="edge")
        half = all(c.kind in FROM_DENSITY for c in chans)  # half floats are plenty (the file's size)
        out.append(vdb.array_grid(name, array, transform, flip, half=half, offset=-PAD))
    return out
