# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender's user interface for the add-on, by job: ``panels`` (the sidebar), ``tf_plot`` (the
transfer-function plot, pure numpy), ``look_ops`` (operators that edit a look), ``render_job``
(Render Illustration), ``import_ops`` (import, re-import, samples, drag and drop), ``missing_cache``
(scans whose grid file is gone), ``reporting`` (every operator failure reported in words)."""

from __future__ import annotations


def modules() -> tuple:
    from . import import_ops, look_ops, missing_cache, panels, render_job

    return (import_ops, look_ops, render_job, missing_cache, panels)
