# SPDX-License-Identifier: GPL-3.0-or-later
"""Scan -> normalised volume -> OpenVDB grids (filters, curvature, depth, labels) and the cached import pipeline."""

__all__ = [
    "curvature",
    "filters3d",
    "gradients",
    "grid_writer",
    "label_grids",
    "normalise",
    "pipeline",
    "surface_depth",
    "vdb_grids",
    "vdb_writer_process",
]
