# SPDX-License-Identifier: GPL-3.0-or-later
"""The faces of a scan's box are no surface: where its field of view ends, tissue is cut, not bounded.

A renderer sees the volume end at the box: past its last voxel the density falls to nothing, and the
partial-volume normals of the anatomy just beneath a face (the gradient of a surface the cut grazes)
point along the face. Drawn as they are, a cut through tissue becomes a line: a contour where the face
is seen edge-on, a ring of contours where it is seen face-on. The normals of the face's own voxels
(``FACE_VOXELS``) are therefore zero (no surface there): the material then takes such a sample's normal to
be the view's (``shader_nodes.sample_quantities``), so the cut reads as tissue turned to the viewer, a clean
open section, with no contour, edge enhancement or rim along it. One voxel, not the gradient filter's
reach (2): the next voxel's normal is the tissue's own within 0.1 (the replicated edge bends it a little),
and seen edge-on every zeroed layer is a band shaded as facing the viewer beside tissue that is not (two
layers: 4.6/255 darker along the phantom's cut than the uncut phantom there, one: 2.4/255). The density
ramp past the last voxel centres, the other band the box's faces drew, is cut by the material
(``shader_nodes.scan_box``). Pure numpy.
"""

from __future__ import annotations

import numpy as np

FACE_VOXELS = 1  # voxels at each face of the box whose normals are cleared (the face's own layer)


def open_faces(normal: np.ndarray, voxels: int = FACE_VOXELS) -> np.ndarray:
    """``normal`` ([z, y, x, 3]) with the vectors within ``voxels`` of each face of the box set to 0, in place."""
    for axis in range(3):
        k = min(voxels, normal.shape[axis])
        index = [slice(None)] * normal.ndim
        for part in (slice(0, k), slice(normal.shape[axis] - k, None)):
            index[axis] = part
            normal[tuple(index)] = 0
    return normal
