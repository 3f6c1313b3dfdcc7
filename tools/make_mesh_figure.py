# SPDX-License-Identifier: GPL-3.0-or-later
"""The meshes page's figure: exported .glb files read back by Blender's glTF importer and drawn by
Workbench (their own colours, orthographic), one tile per group of files, side by side.

    python -m npr_anatomy_addon export-mesh sample_configs/toon_bone.toml \
        --scan npr_anatomy_addon/data/samples/ct_head/CThead.mha --output /tmp/m/head
    python -m npr_anatomy_addon export-mesh sample_configs/ct_labels_liver_focus.toml \
        --scan ../shared/data/ct_abdomen/example_ct.nii.gz --labels ../shared/data/ct_abdomen/example_seg.nii.gz \
        --output /tmp/m/abdomen
    python tools/make_mesh_figure.py docs/meshes.png ANTERIOR /tmp/m/head/bone.glb \
        -- POSTERIOR /tmp/m/abdomen/liver.glb /tmp/m/abdomen/vertebrae_*.glb

A tile is seen from the front (ANTERIOR: the patient's left on the right) or the back (POSTERIOR).
"""

from __future__ import annotations

import os
import sys
import tempfile

import bpy
import numpy as np
from mathutils import Vector
from PIL import Image

TILE = 320


def tile(files: list, view: str, out: str) -> None:
    """One Workbench render of ``files`` (.glb) seen from ``view``, framed on their bounds."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    for f in files:
        bpy.ops.import_scene.gltf(filepath=f)
    pts = np.array([o.matrix_world @ Vector(c) for o in scene.objects if o.type == "MESH" for c in o.bound_box])
    lo, hi = pts.min(0), pts.max(0)
    centre, size = (lo + hi) / 2, float((hi - lo).max())
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.data.type, cam.data.ortho_scale = "ORTHO", size * 1.1
    back = view == "POSTERIOR"  # LPS: the patient's front is -Y
    cam.location = (centre[0], centre[1] + (2 if back else -2) * size, centre[2])
    cam.rotation_euler = (np.pi / 2, 0.0, np.pi if back else 0.0)
    cam.data.clip_end = 10 * size
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x = scene.render.resolution_y = TILE
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "MATERIAL"
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)


def main(argv: list) -> None:
    out, groups = argv[0], " ".join(argv[1:]).split(" -- ")
    with tempfile.TemporaryDirectory() as tmp:
        tiles = []
        for k, group in enumerate(groups):
            view, *files = group.split()
            path = os.path.join(tmp, f"{k}.png")
            tile(files, view, path)
            rgba = Image.open(path).convert("RGBA")
            tiles.append(Image.alpha_composite(Image.new("RGBA", rgba.size, "white"), rgba).convert("RGB"))
    sheet = Image.new("RGB", (TILE * len(tiles), TILE), "white")
    for k, im in enumerate(tiles):
        sheet.paste(im, (k * TILE, 0))
    sheet.save(out, optimize=True)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1:])
