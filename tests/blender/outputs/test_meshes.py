# SPDX-License-Identifier: GPL-3.0-or-later
"""Meshes out, on real scans: the CT head's bone surface where the scan's bone voxels are, in millimetres,
in the scan object's world placement (read back from the STL with numpy, from the OBJ, and from the .glb
through Blender's own importer), no more triangles than asked, the files with the umask's mode and the
user's scene as it was; the abdomen label look's liver mesh over the liver label (from the command line);
bad input in one line, nothing written; the panel's Meshes and its operator."""

from __future__ import annotations

import os
import stat

import bpy
import numpy as np
import pytest
from support.paths import HEAD_SMALL, ROOT, SHARED_DATA

from npr_anatomy_addon import api
from npr_anatomy_addon.__main__ import main
from npr_anatomy_addon.outputs import mesh_surfaces
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene.scan_object import grid_path, scan_meta
from npr_anatomy_addon.volume import label_grids
from npr_anatomy_addon.volume import vdb_grids as vdb

LIVER_LOOK = os.path.join(ROOT, "sample_configs", "ct_labels_liver_focus.toml")
CT = os.path.join(SHARED_DATA, "ct_abdomen", "example_ct.nii.gz")
SEG = os.path.join(SHARED_DATA, "ct_abdomen", "example_seg.nii.gz")
HEAD_FACES = 4000
UMASK = 0o027


def read_stl(path) -> np.ndarray:
    """(n, 3, 3) triangles of a binary STL, as written (millimetres)."""
    data = open(path, "rb").read()
    n = int(np.frombuffer(data[80:84], np.uint32)[0])
    rec = np.frombuffer(data[84:], np.dtype([("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")]), count=n)
    assert len(data) == 84 + 50 * n, "a whole binary STL"
    return rec["v"].reshape(n, 3, 3).astype(np.float64)


def part_sizes(tris: np.ndarray) -> np.ndarray:
    """Faces per loose part (connected through shared vertices) of a triangle soup, largest first."""
    _, corner = np.unique(np.round(tris.reshape(-1, 3), 4), axis=0, return_inverse=True)
    faces = corner.reshape(-1, 3)
    parent = np.arange(corner.max() + 1)
    a, b = np.r_[faces[:, 0], faces[:, 1]], np.r_[faces[:, 1], faces[:, 2]]
    while True:  # union by the smaller root, then pointer jumping, until no edge joins two roots
        pa, pb = parent[a], parent[b]
        if np.array_equal(pa, pb):
            break
        np.minimum.at(parent, pa, pb)
        np.minimum.at(parent, pb, pa)
        while not np.array_equal(parent, parent[parent]):
            parent = parent[parent]
    return np.sort(np.unique(parent[faces[:, 0]], return_counts=True)[1])[::-1]


def grid_world_points(obj, grid_name, shape, keep, dtype=np.float32) -> np.ndarray:
    """World positions, in mm, of the voxels of a scan object's grid where ``keep(values)`` holds."""
    ov = vdb.openvdb_module()
    grid = ov.read(grid_path(obj), grid_name)
    flip = bool(grid["npr_flip"]) if "npr_flip" in grid else False
    values = vdb.read_array(grid, shape, flip, dtype)
    xf = grid.transform
    origin = np.array(xf.indexToWorld((0, 0, 0)))
    cols = np.stack([np.array(xf.indexToWorld(tuple(float(i == k) for i in range(3)))) - origin for k in range(3)], 1)
    if flip:
        cols[:, 0] *= -1
    local = np.argwhere(keep(values)) @ cols.T + origin
    world = np.array(obj.matrix_world)
    return (local @ world[:3, :3].T + world[:3, 3]) / scan_meta(obj)["scale"]


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    """The small CT head, moved and turned in the scene, its default look's meshes written (umask 027)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    d = tmp_path_factory.mktemp("meshes")
    obj = api.import_scan(HEAD_SMALL, cache_dir=str(d / "cache"))
    obj.location = (0.04, -0.02, 0.01)
    obj.rotation_euler = (0.0, 0.0, 0.5)
    bpy.context.view_layer.update()
    blocks = {
        k: len(getattr(bpy.data, k))
        for k in ("objects", "meshes", "materials", "node_groups", "volumes", "scenes", "collections", "images")
    }
    scene = bpy.context.scene
    old = os.umask(UMASK)
    try:
        written = api.export_meshes(obj, d / "out", faces=HEAD_FACES)
    finally:
        os.umask(old)
    after = {k: len(getattr(bpy.data, k)) for k in blocks}
    return {"obj": obj, "out": d / "out", "written": written, "blocks": (blocks, after), "scene": scene}


def test_the_bone_mesh_lies_where_the_scans_bone_is_in_millimetres(head):
    """The bone surface's bounds (the STL read with numpy) within a voxel of the bone voxels' extent, both
    taken in the scan object's world placement (moved and turned here), and inside its world bounds."""
    obj = head["obj"]
    tris = read_stl(head["out"] / "bone.stl")
    assert len(tris) <= HEAD_FACES and len(tris) > HEAD_FACES * 0.9, len(tris)
    look = api.look_of(obj)
    threshold = mesh_surfaces.level_threshold(look, 0)
    assert 0.46 <= threshold < 0.52, "bone's threshold: where the transfer function makes bone show"
    shape = tuple(int(s) for s in scan_meta(obj)["size"][::-1])
    bone = grid_world_points(obj, "density", shape, lambda v: v >= threshold)
    spacing = max(scan_meta(obj)["spacing"])
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    assert np.all(np.abs(lo - bone.min(0)) <= spacing + 1.0), (lo, bone.min(0))
    assert np.all(np.abs(hi - bone.max(0)) <= spacing + 1.0), (hi, bone.max(0))
    box_lo, box_hi = (np.array(v) / scan_meta(obj)["scale"] for v in camera_mod.world_bounds(obj))
    assert np.all(lo >= box_lo - 0.5) and np.all(hi <= box_hi + 0.5), "inside the volume object's world bounds"
    # the OBJ: the same vertices, in millimetres, Z up
    obj_file = open(head["out"] / "bone.obj").read().splitlines()
    verts = np.array([[float(x) for x in ln.split()[1:4]] for ln in obj_file if ln.startswith("v ")])
    assert np.allclose(verts.min(0), lo, atol=0.01) and np.allclose(verts.max(0), hi, atol=0.01)
    assert any(ln.startswith("usemtl bone") for ln in obj_file) and "Kd" in open(head["out"] / "bone.mtl").read()


def test_the_glb_reads_back_in_metres_named_and_coloured_and_the_scene_is_as_it_was(head, tmp_path):
    files = sorted(os.path.basename(p) for p in head["written"])
    assert files == sorted(f"{n}.{e}" for n in ("bone", "skin") for e in ("glb", "stl", "obj", "mtl")), files
    modes = {n: stat.S_IMODE(os.stat(head["out"] / n).st_mode) for n in os.listdir(head["out"])}
    assert set(modes.values()) == {0o666 & ~UMASK}, {n: oct(m) for n, m in modes.items()}
    before, after = head["blocks"]
    assert before == after, "every scratch datablock removed"
    assert bpy.context.window.scene == head["scene"] and [o.name for o in head["scene"].objects] == [head["obj"].name]
    stl = read_stl(head["out"] / "bone.stl").reshape(-1, 3)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(head["out"] / "bone.glb"))
    imported = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    assert [o.name for o in imported] == ["bone"]
    ob = imported[0]
    pts = np.array([ob.matrix_world @ v.co for v in ob.data.vertices]) * 1000.0
    assert np.allclose(pts.min(0), stl.min(0), atol=0.05) and np.allclose(pts.max(0), stl.max(0), atol=0.05)
    colour = ob.data.materials[0].node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value
    assert np.allclose(colour[:3], mesh_surfaces.level_colour(api.Look(), 0), atol=0.01), "the bone's colour"


def _liver_voxels(obj) -> np.ndarray:
    shape = tuple(int(s) for s in scan_meta(obj)["size"][::-1])
    names = {int(k): v for k, v in scan_meta(obj)["labels"]["names"].items()}
    liver = next(k for k, v in names.items() if v == "liver")
    return grid_world_points(obj, label_grids.IDS_GRID, shape, lambda v: v == liver, np.int32)


@pytest.mark.skipif(not os.path.isfile(CT) or not os.path.isfile(SEG), reason="shared abdomen CT not present")
def test_the_abdomen_label_looks_liver_mesh_sits_over_the_liver(tmp_path, capsys):
    out = tmp_path / "meshes"
    assert (
        main(
            [
                "export-mesh",
                LIVER_LOOK,
                "--scan",
                CT,
                "--labels",
                SEG,
                "--output",
                str(out),
                "--format",
                "stl,glb",
                "--faces",
                "20000",
                "--cache-dir",
                str(tmp_path / "cache"),
            ]
        )
        == 0
    ), capsys.readouterr().err
    stems = {os.path.splitext(n)[0] for n in os.listdir(out)}
    assert {"liver", "vertebrae_L1", "bone", "skin"} <= stems and not {n for n in os.listdir(out) if n.endswith(".obj")}
    obj = next(o for o in bpy.data.objects if o.type == "VOLUME")
    voxels = _liver_voxels(obj)
    tris = read_stl(out / "liver.stl")
    assert len(tris) <= 20000
    centroid = tris.mean(axis=1).mean(axis=0)
    assert np.all(centroid >= voxels.min(0)) and np.all(centroid <= voxels.max(0)), (centroid, voxels.min(0))
    # mostly overlapping: nearly every vertex lies within a voxel of the liver's voxels
    spacing = max(scan_meta(obj)["spacing"])
    step = np.array(scan_meta(obj)["spacing"])
    cells = {tuple(c) for c in np.floor(voxels / step).astype(int)}
    near = [
        any((c[0] + a, c[1] + b, c[2] + e) in cells for a in (-1, 0, 1) for b in (-1, 0, 1) for e in (-1, 0, 1))
        for c in np.floor(tris.reshape(-1, 3)[::7] / step).astype(int)
    ]
    assert np.mean(near) > 0.95, np.mean(near)
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    assert np.all(np.abs(lo - voxels.min(0)) <= 2 * spacing) and np.all(np.abs(hi - voxels.max(0)) <= 2 * spacing)
    # the bone's surface without the noise's specks (1239 loose parts, 1167 of them under 50 faces, before)
    parts = part_sizes(read_stl(out / "bone.stl"))
    assert len(parts) < 60 and parts[-1] >= 50, (len(parts), parts[-5:])


def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys):
    clear = tmp_path / "clear.toml"
    clear.write_text(
        "format = 1\n" + "".join(f"[look.transfer_function.{p}]\nopacity = 0.0\n" for p in ("skin", "bone", "other"))
    )
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    cache = str(tmp_path / "cache")
    for look, out, words in (
        (clear, tmp_path / "none", "no level of the look shows anything"),
        (LIVER_LOOK, a_file, "is a file, not a folder"),
    ):
        assert main(["export-mesh", str(look), "--scan", HEAD_SMALL, "--output", str(out), "--cache-dir", cache]) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    assert not (tmp_path / "none").exists() and a_file.read_text() == "x"


def test_the_panels_meshes_export_into_the_scenes_folder(panel_scan, tmp_path):
    from support import layout_check

    from npr_anatomy_addon.ui import mesh_export

    scene = bpy.context.scene
    drawn = layout_check.draw(mesh_export.NPR_ANATOMY_PT_meshes, bpy.context)
    assert {mesh_export.FOLDER, mesh_export.FACES, mesh_export.FORMATS} <= drawn.props_drawn()
    assert "npr_anatomy.export_meshes" in drawn.operators_drawn() and not drawn.untold()
    setattr(scene, mesh_export.FOLDER, str(tmp_path / "m"))
    setattr(scene, mesh_export.FACES, 1500)
    setattr(scene, mesh_export.FORMATS, {"STL"})
    panel_scan.npr_anatomy.look.transfer_function.skin.opacity = 0.0  # the skin shows nothing: no skin mesh
    objects = [o.name for o in bpy.data.objects]
    assert bpy.ops.npr_anatomy.export_meshes() == {"FINISHED"}
    assert sorted(os.listdir(tmp_path / "m")) == ["bone.stl"]
    assert len(read_stl(tmp_path / "m" / "bone.stl")) <= 1500
    assert [o.name for o in bpy.data.objects] == objects and len(bpy.data.scenes) == 1
    setattr(scene, mesh_export.FOLDER, "//meshes")  # an unsaved .blend: refused in words
    with pytest.raises(RuntimeError, match="save the .blend first"):
        bpy.ops.npr_anatomy.export_meshes()
