# SPDX-License-Identifier: GPL-3.0-or-later
"""Where the field of view ends the scan's box is no surface: a phantom cut through its middle keeps the
normals of the uncut one inside, and none at the faces (where the cut tissue would be drawn as a line)."""

from __future__ import annotations

import numpy as np
import SimpleITK as sitk
from support.phantom import write_phantom

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.io.readers import read_scan
from npr_anatomy_addon.volume.normalise import compute_grids
from npr_anatomy_addon.volume.open_faces import FACE_VOXELS, open_faces


def test_the_faces_of_the_box_have_no_normals():
    normal = np.ones((6, 7, 8, 3), np.float16)
    open_faces(normal)
    k = FACE_VOXELS
    assert not normal[:k].any() and not normal[-k:].any() and not normal[:, :k].any() and not normal[:, :, -k:].any()
    assert (normal[k:-k, k:-k, k:-k] == 1).all()


def test_a_cut_phantom_keeps_its_normals_inside_and_none_at_the_cut(tmp_path):
    full_path = write_phantom(tmp_path / "full.mha")
    sitk.WriteImage(sitk.ReadImage(full_path)[20:96, :, :], str(tmp_path / "cut.mha"))  # x 20..95: both spheres cut
    settings = ImportSettings()
    full = compute_grids(read_scan(full_path), settings)
    cut = compute_grids(read_scan(str(tmp_path / "cut.mha")), settings)
    k = FACE_VOXELS
    # the gradient is the scan's own up to the faces (the filter replicates the edge; no jump to empty space):
    # within the filter's reach (2 voxels) the replicated edge bends it a little, beyond it not at all
    near_cut = cut.normal[:, :, k : k + 1].astype(np.float32)
    near_full = full.normal[:, :, 20 + k : 21 + k].astype(np.float32)
    assert np.abs(near_cut - near_full).max() < 0.12
    inside_cut = cut.normal[:, :, 2:-2].astype(np.float32)
    inside_full = full.normal[:, :, 22:94].astype(np.float32)
    assert np.abs(inside_cut - inside_full).max() < 0.02
    assert not cut.normal[:, :, :k].any() and not cut.normal[:, :, -k:].any()
    # the uncut scan has a surface's normal where the cut's face lies (the soft sphere's top, cut at its middle):
    # drawn there, the cut would show that surface's contour
    assert np.linalg.norm(full.normal[56, 32, 95].astype(np.float32)) > 0.1
    assert not cut.normal[56, 32, -1].any()
