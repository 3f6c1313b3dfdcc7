# SPDX-License-Identifier: GPL-3.0-or-later
"""Meshes out: each visible level's surface (and, in a label look, each visible label's) as a mesh in real
millimetres, for 3D printing and the web.

All of it is Blender's own: the surface is Geometry Nodes' *Grid to Mesh* (OpenVDB's volume-to-mesh) on
the scan object's grids, read through *Object Info* in the scan object's world placement; a level's
threshold comes from the look's transfer function (where the level's opacity first reaches half its
most, on this scan), a label's from its membership grid (the label's mask smoothed about a voxel, 0.5
its boundary: ``volume.label_grids``, the same field the label levels render); a *Smooth* modifier
takes the voxel steps away, a *Decimate* modifier brings it down to the asked number of triangles, and
Blender's exporters write it: glTF binary (``.glb``, its material in the level's or label's colour),
STL and OBJ (with its ``.mtl``).

Coordinates are the scan object's world coordinates, in millimetres at the import's scale: the
patient's LPS axes about the scan's centre (or its file's own origin with *Keep origin*). STL and OBJ
are written in millimetres with Z up (Forward Y, Up Z, as Blender holds them: a re-imported file sits
on the scan); glTF in metres, Y up, as its specification has it (Blender's importer turns it back).

Everything is made in a scratch scene that is removed afterwards: the user's scene, selection and
objects are as they were, and nothing is left in the .blend.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from typing import Any, Callable, Iterator

import bpy
from mathutils import Matrix

from ..core.errors import NprAnatomyError
from ..look.model import Look
from ..scene.scan_object import grid_path, scan_meta
from ..volume import label_grids
from .mesh_surfaces import (
    DEFAULT_FACES,
    FORMATS,
    Surface,
    check_faces,
    check_folder,
    file_stem,
    label_roles,
    make_folder,
    parse_formats,
    surfaces,
)

SCRATCH = ".NPR Anatomy mesh export"  # the scratch scene and its datablocks
SMOOTH_FACTOR, SMOOTH_ITERATIONS = 0.5, 6  # the Smooth modifier's: the voxel steps gone, the shape kept
# Loose parts below this many faces of Grid to Mesh (at the voxel size: a blob a few voxels across) are noise
MIN_PART_FACES = 100


# --------------------------------------------------------------------------------------------
# Making and writing the meshes (Blender)
# --------------------------------------------------------------------------------------------


@contextmanager
def _scratch() -> Iterator[tuple]:
    """(scene, made): a scene of its own the meshes are made and exported in (the context's scene and
    view layer meanwhile); every datablock appended to ``made`` and the scene are removed afterwards."""
    scene = bpy.data.scenes.new(SCRATCH)
    window = bpy.context.window
    shown = window.scene if window is not None else None
    made: list = []
    try:
        with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
            yield scene, made
    finally:
        for block in reversed(made):
            for kind, coll in (
                (bpy.types.Object, bpy.data.objects),
                (bpy.types.Mesh, bpy.data.meshes),
                (bpy.types.Material, bpy.data.materials),
                (bpy.types.NodeTree, bpy.data.node_groups),
                (bpy.types.Volume, bpy.data.volumes),
            ):
                if isinstance(block, kind):
                    coll.remove(block)
        # the glTF exporter makes the scene it exports its window's scene, and leaves it so: put back
        if shown is not None and window.scene != shown:
            window.scene = shown
        bpy.data.scenes.remove(scene)


def _surface_tree(source: Any, surface: Surface, box: list) -> Any:
    """Geometry Nodes: ``source``'s grid of ``surface`` (a vector grid's channel) -> Grid to Mesh, in the
    volume's object space, the points kept inside ``box`` ([lo, hi], object space: the scan's voxels): a
    surface that leaves the scan (a label grid reaches beyond it) is closed where the scan ends."""
    tree = bpy.data.node_groups.new(f"{SCRATCH} {surface.name}", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = tree.nodes, tree.links
    info = nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = source
    info.transform_space = "ORIGINAL"
    get = nodes.new("GeometryNodeGetNamedGrid")
    get.data_type = "VECTOR" if surface.channel >= 0 else "FLOAT"
    get.inputs["Name"].default_value = surface.grid
    to_mesh = nodes.new("GeometryNodeGridToMesh")
    to_mesh.inputs["Threshold"].default_value = surface.threshold
    links.new(info.outputs["Geometry"], get.inputs["Volume"])
    if surface.channel >= 0:
        sep = nodes.new("ShaderNodeSeparateXYZ")
        links.new(get.outputs["Grid"], sep.inputs[0])
        links.new(sep.outputs[surface.channel], to_mesh.inputs["Grid"])
    else:
        links.new(get.outputs["Grid"], to_mesh.inputs["Grid"])
    low, high = nodes.new("ShaderNodeVectorMath"), nodes.new("ShaderNodeVectorMath")
    low.operation, high.operation = "MINIMUM", "MAXIMUM"
    links.new(nodes.new("GeometryNodeInputPosition").outputs[0], low.inputs[0])
    low.inputs[1].default_value, high.inputs[1].default_value = box[1], box[0]
    links.new(low.outputs[0], high.inputs[0])
    inside = nodes.new("GeometryNodeSetPosition")
    links.new(_without_specks(tree, to_mesh.outputs["Mesh"]), inside.inputs["Geometry"])
    links.new(high.outputs[0], inside.inputs["Position"])
    links.new(inside.outputs["Geometry"], nodes.new("NodeGroupOutput").inputs[0])
    return tree


def _without_specks(tree: Any, mesh: Any) -> Any:
    """``mesh`` (a socket) without its loose parts of fewer than ``MIN_PART_FACES`` faces (its largest part
    kept, however small): the specks the scan's noise leaves around a threshold (hundreds on the abdomen
    CT's bone), which a print would carry as loose crumbs and which would take the decimation's triangles
    from the real surface."""
    nodes, links = tree.nodes, tree.links
    per_part = nodes.new("GeometryNodeAccumulateField")
    per_part.data_type, per_part.domain = "INT", "FACE"
    per_part.inputs["Value"].default_value = 1
    links.new(nodes.new("GeometryNodeInputMeshIsland").outputs["Island Index"], per_part.inputs["Group ID"])
    largest = nodes.new("GeometryNodeAttributeStatistic")
    largest.data_type, largest.domain = "FLOAT", "FACE"
    links.new(mesh, largest.inputs["Geometry"])
    links.new(per_part.outputs["Total"], largest.inputs["Attribute"])
    bar = nodes.new("ShaderNodeMath")  # the largest part always stays: a small structure is not a speck
    bar.operation = "MINIMUM"
    bar.inputs[0].default_value = MIN_PART_FACES
    links.new(largest.outputs["Max"], bar.inputs[1])
    small = nodes.new("ShaderNodeMath")
    small.operation = "LESS_THAN"
    links.new(per_part.outputs["Total"], small.inputs[0])
    links.new(bar.outputs[0], small.inputs[1])
    drop = nodes.new("GeometryNodeDeleteGeometry")
    drop.domain = "FACE"
    links.new(mesh, drop.inputs["Geometry"])
    links.new(small.outputs[0], drop.inputs["Selection"])
    return drop.outputs["Geometry"]


def _decimated(obj: Any, faces: int) -> Any:
    """``obj`` evaluated with its Decimate modifier's ratio set so it has at most ``faces`` triangles."""
    dec = obj.modifiers["decimate"]
    depsgraph = bpy.context.evaluated_depsgraph_get()
    dec.ratio = 1.0
    depsgraph.update()
    n = len(obj.evaluated_get(depsgraph).data.polygons)
    ratio = 1.0
    for _ in range(6):  # collapsing lands within a few triangles of the ratio: tightened until it fits
        ev = obj.evaluated_get(depsgraph)
        got = len(ev.data.polygons)
        if got <= faces:
            return ev
        ratio = min(ratio * 0.999, ratio * faces / got) if ratio < 1.0 else faces / max(n, 1)
        dec.ratio = ratio
        depsgraph.update()
    raise NprAnatomyError(f"{obj.name}: the mesh could not be decimated to {faces} triangles")


def make_mesh(source: Any, surface: Surface, faces: int, box: list, mm_per_unit: float, made: list) -> Any:
    """A new mesh (in ``made``) of ``surface`` on the volume object ``source`` (``box``: its scan's, in its
    object space): smoothed, triangulated, decimated to at most ``faces`` triangles, in metres (world
    coordinates x ``mm_per_unit`` / 1000), smooth shaded, with a material in the surface's colour; None
    when the surface is empty."""
    tree = _surface_tree(source, surface, box)
    made.append(tree)
    work = bpy.data.objects.new(f"{SCRATCH} {surface.name}", bpy.data.meshes.new(f"{SCRATCH} {surface.name}"))
    made += [work.data, work]
    bpy.context.scene.collection.objects.link(work)
    work.modifiers.new("surface", "NODES").node_group = tree
    smooth = work.modifiers.new("smooth", "SMOOTH")
    smooth.factor, smooth.iterations = SMOOTH_FACTOR, SMOOTH_ITERATIONS
    work.modifiers.new("triangulate", "TRIANGULATE")
    work.modifiers.new("decimate", "DECIMATE")
    ev = _decimated(work, faces)
    if not len(ev.data.polygons):
        return None
    mesh = bpy.data.meshes.new_from_object(ev)
    made.append(mesh)
    mesh.name = surface.name
    mesh.transform(Matrix.Scale(mm_per_unit / 1000.0, 4) @ source.matrix_world)
    mesh.validate()
    mesh.shade_smooth()
    mesh.materials.clear()  # the evaluated mesh's empty slot: the faces take the surface's material
    mesh.materials.append(_material(surface, made))
    return mesh


def _material(surface: Surface, made: list) -> Any:
    """A material in the surface's colour: the Principled BSDF's base colour (what glTF and OBJ carry)
    and the viewport's."""
    mat = bpy.data.materials.new(surface.name)
    made.append(mat)
    mat.diffuse_color = (*surface.colour, 1.0)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*surface.colour, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.6
    return mat


def _gltf(path: str) -> None:
    """The selected objects of the context's scene (only that scene: ``use_active_scene``) as a .glb."""
    bpy.ops.export_scene.gltf(
        filepath=path,
        export_format="GLB",
        use_active_scene=True,
        use_selection=True,
        export_yup=True,
        export_apply=False,
        export_materials="EXPORT",
        export_cameras=False,
        export_lights=False,
        export_animations=False,
        export_extras=False,
    )


# STL and OBJ: millimetres (the mesh is in metres), Z up as Blender holds it (no axis change)
_MILLIMETRES = {
    "export_selected_objects": True,
    "global_scale": 1000.0,
    "forward_axis": "Y",
    "up_axis": "Z",
    "apply_modifiers": False,
}


def _export(path: str, fmt: str) -> None:
    """The selected objects of the context's scene to ``path`` in ``fmt`` (Blender's exporters)."""
    if fmt == "glb":
        _gltf(path)
    elif fmt == "stl":
        bpy.ops.wm.stl_export(filepath=path, **_MILLIMETRES)
    else:
        bpy.ops.wm.obj_export(
            filepath=path, export_uv=False, export_materials=True, export_triangulated_mesh=True, **_MILLIMETRES
        )


def write_mesh(mesh: Any, folder: str, formats: tuple, made: list) -> list[str]:
    """``mesh`` written to ``folder`` in each of ``formats`` (``<mesh name>.glb``, ...): exported into a
    temporary folder beside, then moved into place (a reader never sees half a file; an OBJ keeps its
    ``.mtl`` name). The files' mode is what the exporters give (0666 less the umask)."""
    scene = bpy.context.scene
    obj = bpy.data.objects.new(mesh.name, mesh)
    made.append(obj)
    scene.collection.objects.link(obj)
    for other in scene.objects:
        other.select_set(other == obj)
    scene.view_layers[0].objects.active = obj
    stem = file_stem(mesh.name)
    staging = tempfile.mkdtemp(prefix=".npr-anatomy-", dir=folder)
    written = []
    try:
        for fmt in sorted(formats, key=lambda f: f == "glb"):  # glTF last: it switches the window's scene
            _export(os.path.join(staging, f"{stem}.{fmt}"), fmt)
        for name in sorted(os.listdir(staging)):
            os.replace(os.path.join(staging, name), os.path.join(folder, name))
            written.append(os.path.join(folder, name))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [p for p in written if not p.endswith(".mtl")] + [p for p in written if p.endswith(".mtl")]


class MeshExport:
    """The meshes of a scan object's look, one surface per ``step()`` (the panel's job steps it between
    redraws; ``run`` steps it to the end)."""

    def __init__(self, obj: Any, look: Look, folder: str, formats: Any = FORMATS, faces: int = DEFAULT_FACES):
        self.formats, self.faces = parse_formats(formats), check_faces(faces)
        self.folder = check_folder(folder)
        self.obj_name = obj.name
        self.surfaces = surfaces(obj, look)
        meta = scan_meta(obj)
        self.mm_per_unit, self.box = 1.0 / float(meta.get("scale", 0.001)), meta["bounds"]
        self.done, self.written, self.empty = 0, [], []
        self._label_file = ""

    @property
    def finished(self) -> bool:
        return self.done == len(self.surfaces)

    def _source(self, obj: Any, made: list) -> Any:
        """The volume object the next surface is read from: the scan object, or for a label a scratch
        volume object in its place holding the labels' memberships (a derived .vdb, written once)."""
        surface = self.surfaces[self.done]
        if not surface.label:
            return obj
        if not self._label_file:
            ids = [s.label for s in self.surfaces if s.label]
            self._label_file = label_grids.write_derived_grids(grid_path(obj), label_roles(ids), scan_meta(obj))
        vol = bpy.data.volumes.new(f"{SCRATCH} labels")
        made.append(vol)
        vol.filepath = self._label_file
        if not vol.grids.load():
            raise NprAnatomyError(
                f"{self._label_file}: Blender could not load the label grids: {vol.grids.error_message}"
            )
        src = bpy.data.objects.new(f"{SCRATCH} labels", vol)
        made.append(src)
        src.matrix_world = obj.matrix_world
        bpy.context.scene.collection.objects.link(src)
        return src

    def step(self) -> list[str]:
        """Make and write the next surface's mesh; the files written (none for an empty surface)."""
        obj = bpy.data.objects.get(self.obj_name)
        if obj is None:
            raise NprAnatomyError(f"{self.obj_name}: the scan object was removed: mesh export stopped")
        surface = self.surfaces[self.done]
        make_folder(self.folder)
        with _scratch() as (_, made):
            mesh = make_mesh(self._source(obj, made), surface, self.faces, self.box, self.mm_per_unit, made)
            files = write_mesh(mesh, self.folder, self.formats, made) if mesh is not None else []
        if not files:
            self.empty.append(surface.name)
        self.written += files
        self.done += 1
        return files

    def run(self, progress: Callable[[int, int, str], None] | None = None) -> list[str]:
        while not self.finished:
            name = self.surfaces[self.done].name
            self.step()
            if progress is not None:
                progress(self.done, len(self.surfaces), name)
        return self.written
