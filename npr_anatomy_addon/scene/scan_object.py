# SPDX-License-Identifier: GPL-3.0-or-later
"""The scan object: a volume object from a prepared .vdb, its metadata and its NPR material.

Plain functions over ``bpy.data`` (no operator context), so operators, scripts and tests share them.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
from typing import TYPE_CHECKING

import bpy

from ..core.errors import CacheError, ScanError
from ..io.scan_info import ScanInfo
from ..look.model import Look
from ..look.placement import placed
from ..siblings.blender import material as material_nodes
from ..volume import curvature, label_grids

if TYPE_CHECKING:
    from ..volume.pipeline import PreparedVolume


META_KEY = "npr_anatomy"  # JSON of the import metadata, on the volume datablock
GRIDS = ("density", "normal")
_EMPTY = ScanInfo({})


def scan_info(obj: bpy.types.Object) -> ScanInfo:
    """The import metadata of a scan object (empty, and false, for other objects)."""
    data = getattr(obj, "data", None)
    if not isinstance(data, bpy.types.Volume) or META_KEY not in data:
        return _EMPTY
    return ScanInfo.decode(data[META_KEY]) or _EMPTY


def scan_meta(obj: bpy.types.Object) -> dict:
    """The import metadata as a plain dict (or {} for other objects)."""
    return scan_info(obj).meta


def is_scan(obj: bpy.types.Object) -> bool:
    return obj is not None and obj.type == "VOLUME" and bool(scan_info(obj))


def grid_path(obj: bpy.types.Object) -> str:
    """The absolute path of a scan object's .vdb grid file."""
    return os.path.abspath(bpy.path.abspath(obj.data.filepath, library=obj.data.library))


def missing_grid(obj: bpy.types.Object) -> str:
    """The grid file's path when it is missing (a .blend moved without its cache, a deleted cache), else ""."""
    path = grid_path(obj)
    return "" if os.path.isfile(path) else path


def missing_grid_text(obj: bpy.types.Object) -> str:
    """One line saying which grid file is missing and what to do ("" when it is there)."""
    path = missing_grid(obj)
    if not path:
        return ""
    source = scan_info(obj).source
    fix = (
        f"re-import it from {source} (NPR Anatomy panel: Re-import Missing Grids)"
        if source and os.path.exists(source)
        else f"its scan {source or '(unknown)'} is not there either: import the scan again"
    )
    return (
        f"{obj.name}: its grid file {path} is missing (the .blend was moved without its cache folder, or "
        f"the cache was deleted); {fix}"
    )


def check_grid(obj: bpy.types.Object) -> None:
    """CacheError when the scan object's grid file is missing: it would render as empty space."""
    text = missing_grid_text(obj)
    if text:
        raise CacheError(text)


def _blend_relative(path: str) -> str:
    """A ``//`` path when the .blend is saved and the file is on the same drive, else absolute."""
    if bpy.data.filepath:
        try:
            return bpy.path.relpath(path)
        except ValueError:  # other drive (Windows)
            pass
    return path


def create_scan_object(
    prepared: PreparedVolume,
    collection: bpy.types.Collection | None = None,
    name: str | None = None,
    look: Look | None = None,
    validated: bool = False,
) -> bpy.types.Object:
    """Make a volume object for a :class:`~.pipeline.PreparedVolume` and link it into ``collection``.

    Its material is the NPR material of ``look`` (validated here, a script's entry point, unless the
    caller did: ``validated=True``; default: :class:`~.look.Look`, focus + context). Loads the grids
    and checks that ``density``, ``normal`` and ``gradient`` are there; on any failure every
    datablock made here is removed again and ScanError is raised.
    """
    meta = prepared.meta
    name = name or meta.get("name", "Scan")
    collection = collection or bpy.context.scene.collection
    created = []
    try:
        vol = _new_volume(prepared, name)
        created.append(vol)
        look = Look() if look is None else look if validated else look.validate()
        look = _with_cutter(placed(look, meta, name), meta, name, None, created)
        meta = label_grid_meta(vol, look, meta, name)
        mat = bpy.data.materials.new(f"{name} NPR")
        created.append(mat)
        material_nodes.build_npr_material(mat.name, look, meta, material=mat)
        vol.materials.append(mat)
        obj = bpy.data.objects.new(name, vol)
        created.append(obj)
        material_nodes.bind_object(mat, obj)
        collection.objects.link(obj)
        _with_cutter(look, meta, name, obj, created)
    except BaseException:
        remove_datablocks(created)
        raise
    return obj


def _new_volume(prepared, name):
    meta = prepared.meta
    vol = bpy.data.volumes.new(name)
    try:
        vol.filepath = _blend_relative(prepared.vdb_path)
        vol.sequence_mode = "REPEAT"
        if not vol.grids.load():
            raise ScanError(prepared.vdb_path, f"Blender could not load the grids: {vol.grids.error_message}")
        missing = set(GRIDS) - {g.name for g in vol.grids}
        if missing:
            raise ScanError(prepared.vdb_path, f"grid(s) {', '.join(sorted(missing))} missing from the file")
    except BaseException:
        bpy.data.volumes.remove(vol)
        raise
    vol[META_KEY] = json.dumps(meta)
    vol.render.space = "OBJECT"
    vol.render.step_size = float(meta["voxel_size"])
    vol.display.density = 0.5
    return vol


def replace_scan_data(obj: bpy.types.Object, prepared: PreparedVolume, look: Look) -> bpy.types.Object:
    """Re-import: the object gets a volume of ``prepared`` (other import settings), keeping its
    material, look, transform and name. The old volume datablock is removed if nothing else uses it."""
    old = obj.data
    vol = _new_volume(prepared, old.name)
    for mat in old.materials:
        vol.materials.append(mat)
    obj.data = vol
    if old.users == 0:
        bpy.data.volumes.remove(old)
    # the new grids may differ (a 3D filter added or dropped): rebuild the material for them
    look = _with_cutter(placed(look, prepared.meta, obj.name), prepared.meta, obj.name, obj)
    material_nodes.build_npr_material(
        vol.materials[0].name, look, label_grid_meta(vol, look, prepared.meta, obj.name), material=vol.materials[0]
    )
    material_nodes.bind_object(vol.materials[0], obj)
    return obj


def apply_look(
    obj: bpy.types.Object, look: Look, parts: set | None = None, validated: bool = False
) -> bpy.types.Material:
    """Apply a look to a scan object's material (values only; a changed style rebuilds its level).
    ``parts``: only what an edit touched (see ``material.update_npr_material``). The look is
    validated here unless the caller did at its entry (``validated=True``: a config just loaded,
    the panel's properties just read)."""
    if not validated:
        look.validate()
    mat = obj.data.materials[0]
    meta = scan_meta(obj)
    look = _with_cutter(placed(look, meta, obj.name), meta, obj.name, obj)
    material_nodes.update_npr_material(mat, look, label_grid_meta(obj.data, look, meta, obj.name), parts)
    material_nodes.bind_object(mat, obj)  # a material built before this version, or without its object
    return mat


def label_grid_meta(vol: bpy.types.Volume, look: Look, meta: dict, name: str) -> dict:
    """``meta`` with the layout of the derived grids ``look`` reads (``label_layout``: label memberships,
    curvature), after making the volume's file hold them (a derived .vdb beside the scan's, written
    once: ``label_grids``). The meta itself for looks without them; LookError when the scan has no
    label map or a level names none of its labels."""
    roles = label_grids.slots(look, meta, name)
    if not roles:
        return meta
    key, where = label_grids.layout(roles)
    needed = {g for g, _ in where.values()}
    if not needed <= {g.name for g in vol.grids}:
        src = os.path.abspath(bpy.path.abspath(vol.filepath, library=vol.library))
        path = label_grids.write_derived_grids(src, roles, meta)
        vol.filepath = _blend_relative(path)
        if not vol.grids.load() or not needed <= {g.name for g in vol.grids}:
            raise ScanError(path, f"Blender could not load the derived grids: {vol.grids.error_message}")
    layout = {"key": key, "levels": {str(r[1]): list(w) for r, w in where.items() if r[0] == "level"}}
    layout.update({r: list(w) for r, w in where.items() if isinstance(r, str)})
    if ("curvature", 0) in where:  # the tensor's components, in curvature.COMPONENTS order
        layout["curvature"] = [list(where[("curvature", k)]) for k in range(len(curvature.COMPONENTS))]
    return dict(meta, label_layout=layout)


# the rotation that points an empty's +Z to a patient direction (object space = LPS: +X left, +Y posterior)
_CUT_ROTATION = {
    "LEFT": (0.0, 90.0, 0.0),
    "RIGHT": (0.0, -90.0, 0.0),
    "POSTERIOR": (-90.0, 0.0, 0.0),
    "ANTERIOR": (90.0, 0.0, 0.0),
    "SUPERIOR": (0.0, 0.0, 0.0),
    "INFERIOR": (180.0, 0.0, 0.0),
}


def _with_cutter(
    look: Look, meta: dict, name: str, parent: bpy.types.Object | None, created: list | None = None
) -> Look:
    """A cutaway without a cutter object (a look file, the command line) gets one: the empty
    "NAME Cutter", parented to the scan, placed by the look's position, direction and size (in mm about
    the tissue's middle, patient axes); the look returned names it. Other looks are returned as they are."""
    cut = look.cutaway
    if not cut.enabled or cut.cutter:
        return look
    ename = f"{name} Cutter"
    empty = bpy.data.objects.get(ename)
    if empty is None:
        empty = bpy.data.objects.new(ename, None)
        (
            bpy.context.scene.collection
            if parent is None or not parent.users_collection
            else parent.users_collection[0]
        ).objects.link(empty)
        if created is not None:
            created.insert(0, empty)
    lo, hi = meta.get("tissue_bounds") or meta["bounds"]
    scale = float(meta["scale"])
    empty.location = [(a + b) / 2 + p * scale for a, b, p in zip(lo, hi, cut.position)]
    empty.rotation_euler = [math.radians(v) for v in _CUT_ROTATION[cut.direction]]
    empty.empty_display_type = "CUBE" if cut.shape == "BOX" else "SINGLE_ARROW"
    empty.empty_display_size = cut.size * scale
    if parent is not None and empty.parent != parent:
        empty.parent = parent
    out = copy.copy(look)
    out.cutaway = dataclasses.replace(cut, cutter=ename)
    return out


def remove_datablocks(blocks: list) -> None:
    for block in reversed(blocks):
        if isinstance(block, bpy.types.Material):
            for g in [g for g in bpy.data.node_groups if g.get("npr_material") == block.name]:
                bpy.data.node_groups.remove(g)
        try:
            if isinstance(block, bpy.types.Object):
                bpy.data.objects.remove(block)
            elif isinstance(block, bpy.types.Volume):
                bpy.data.volumes.remove(block)
            elif isinstance(block, bpy.types.Material):
                bpy.data.materials.remove(block)
            elif isinstance(block, bpy.types.Camera):
                bpy.data.cameras.remove(block)
        except ReferenceError:
            pass
