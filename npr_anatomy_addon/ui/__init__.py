# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender's user interface for the add-on, by job: `panels` (the sidebar), `tf_plot` (the
transfer-function plot, pure numpy), `tf_widget` (the draggable transfer function), `look_library`
(the user's looks and their thumbnails), `look_ops` (operators that edit a look), `render_job`
(Render Illustration), `import_ops` (import, re-import, samples, drag and drop), `missing_cache`
(scans whose grid file is gone), `label_panel` (the labels of a segmentation), `live_engine` (the
Live engine switch), `reporting`
(every operator failure reported in words), `registration` (all of
it registered with Blender)."""

__all__ = [
    "import_job",
    "import_ops",
    "label_panel",
    "level_draw",
    "live_engine",
    "look_library",
    "look_ops",
    "missing_cache",
    "panel_state",
    "panels",
    "prefs",
    "props",
    "registration",
    "render_job",
    "reporting",
    "tf_plot",
    "tf_widget",
]
