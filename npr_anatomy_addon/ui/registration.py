# SPDX-License-Identifier: GPL-3.0-or-later
"""Registering the add-on with Blender: every class of every UI module (each module's ``CLASSES``),
its operators wrapped by ``reporting.guard``, and each module's extra handlers and menu entries."""

from __future__ import annotations

import bpy

from . import (
    import_ops,
    label_panel,
    live_engine,
    look_library,
    look_ops,
    mesh_export,
    missing_cache,
    panels,
    plate_job,
    prefs,
    props,
    render_job,
    tf_widget,
)
from .reporting import guard

# in registration order: preferences and properties first, the panels after the operators they show
MODULES = (
    prefs,
    props,
    import_ops,
    look_ops,
    render_job,
    missing_cache,
    tf_widget,
    look_library,
    live_engine,
    panels,
    label_panel,
    mesh_export,
    plate_job,
)

_registered: list = []
_extras: list = []  # modules registered (their unregister_extra runs on unregister)


def register() -> None:
    """Register every class of every module (each module's ``CLASSES`` list) and menu entries."""
    try:
        for mod in MODULES:
            for cls in mod.CLASSES:
                if issubclass(cls, bpy.types.Operator):
                    guard(cls)
                bpy.utils.register_class(cls)
                _registered.append(cls)
            if hasattr(mod, "register_extra"):
                mod.register_extra()
            _extras.append(mod)
    except BaseException:
        unregister()  # all or nothing: a half-registered add-on cannot be registered again
        raise


def unregister() -> None:
    while _extras:
        mod = _extras.pop()
        if hasattr(mod, "unregister_extra"):
            mod.unregister_extra()
    while _registered:
        bpy.utils.unregister_class(_registered.pop())
