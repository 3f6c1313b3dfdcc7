# SPDX-License-Identifier: GPL-3.0-or-later
"""The scan's box ends in a clean cut: the extinction is kept only between the outermost voxel centres.

Past a scan's last voxel centre the renderer interpolates its density with the empty space beyond
(Blender reads the grid's background, 0, there), so where the field of view cuts through tissue the
density falls from the tissue's to nothing over a voxel, through the densities of every class below it:
the transfer function gives that ramp their colours (a bone cut open gets a rim of soft tissue and
skin), and a ray grazing the face crosses a voxel-thin shell of them, drawn as a faint line along the
cut. Kept between the first and last centres along each axis of the scan's index, every sample
interpolates real voxels only, and the cut is the tissue's own to its edge, half a voxel short of the
box (the normals there are the view's: ``volume.open_faces``).

The sample's voxel index is three dot products of its object-space position with the rows of the inverse
of the import's ``index_to_object`` matrix (set by :func:`apply_scan_box`), so oblique scans are cut along
their own faces.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .build import TreeBuilder, set_socket

ROW_NAMES = ("NPR Scan Index X", "NPR Scan Index Y", "NPR Scan Index Z")  # Combine XYZ: object -> index rows
OFFSET = "NPR Scan Index Offset"  # Combine XYZ: the matrix's translation
LAST = "NPR Scan Last Index"  # Combine XYZ: the last voxel centre's index along each axis
OPEN = 1e9  # an axis not cut (one voxel thick, or metadata without the geometry): no face there


def build_in_box(b: TreeBuilder) -> Any:
    """The factor (1 within the voxel centres' box, 0 beyond) the extinction is multiplied by."""
    tc = b.node("ShaderNodeTexCoord", "NPR Scan Position")
    p = tc.outputs["Object"]
    b.column()
    dots = [b.vmath("DOT_PRODUCT", p, b.combine(0.0, 0.0, 0.0, name=name)) for name in ROW_NAMES]
    index = b.vmath("ADD", b.combine(*dots), b.combine(0.0, 0.0, 0.0, name=OFFSET))
    b.column()
    beyond = b.vmath("SUBTRACT", b.combine(OPEN, OPEN, OPEN, name=LAST), index)
    margin = b.node("ShaderNodeSeparateXYZ")
    b.feed(margin.inputs[0], b.vmath("MINIMUM", index, beyond))
    x, y, z = (margin.outputs[a] for a in "XYZ")
    return b.math("GREATER_THAN", b.math("MINIMUM", x, b.math("MINIMUM", y, z)), -1e-4, name="NPR In Scan Box")


def object_to_index(meta: dict) -> np.ndarray | None:
    """3x4: the voxel index (x, y, z; centres at whole numbers) of an object-space position (column vectors),
    or None for metadata without the import's matrix (imported before it was recorded)."""
    m = meta.get("index_to_object")
    return None if m is None else np.linalg.inv(np.array(m, np.float64))[:3]


def apply_scan_box(tree: Any, meta: dict) -> None:
    """Set the matrix and the last centres of the scan of ``meta`` on a tree built with the box."""
    nodes = tree.nodes
    if nodes.get(LAST) is None:
        return
    matrix, size = object_to_index(meta), meta.get("size", [1, 1, 1])
    for k, name in enumerate(ROW_NAMES):
        cut = matrix is not None and int(size[k]) > 1
        # an open axis: the index is OPEN / 2 everywhere, OPEN / 2 from either face
        row, offset = ((0.0, 0.0, 0.0), OPEN / 2) if matrix is None or not cut else (matrix[k, :3], matrix[k, 3])
        for i in range(3):
            set_socket(nodes[name].inputs[i], float(row[i]))
        set_socket(nodes[OFFSET].inputs[k], float(offset))
        set_socket(nodes[LAST].inputs[k], float(int(size[k]) - 1) if cut else OPEN)
