# SPDX-License-Identifier: GPL-3.0-or-later
"""NPR Anatomy: non-photorealistic volume rendering of CT/MRI scans in Blender.

The same package runs as
1. part of the installed extension (``bl_ext.<repo>.npr_anatomy.npr_anatomy_addon``, registered by
   the extension's top-level ``__init__.py``),
2. a plain package under pytest or scripts with the ``bpy`` module (repository root on ``sys.path``),
3. ``python -m npr_anatomy_addon ...`` (see ``__main__.py``).
``shader_nodes`` is its sibling package in every case; ``siblings`` finds it (the one place).
"""

from __future__ import annotations

__version__ = "0.1.0"

_registered = []
_extras = []      # modules registered (their unregister_extra runs on unregister)


def _modules() -> tuple:
    from . import ui
    from .ui import prefs, props

    return (prefs, props, *ui.modules())


def register() -> None:
    """Register every class of every module (each module's ``CLASSES`` list) and menu entries."""
    import bpy

    from .ui.reporting import guard

    try:
        for mod in _modules():
            for cls in mod.CLASSES:
                if issubclass(cls, bpy.types.Operator):
                    guard(cls)
                bpy.utils.register_class(cls)
                _registered.append(cls)
            if hasattr(mod, "register_extra"):
                mod.register_extra()
            _extras.append(mod)
    except BaseException:
        unregister()   # all or nothing: a half-registered add-on cannot be registered again
        raise


def unregister() -> None:
    import bpy

    while _extras:
        mod = _extras.pop()
        if hasattr(mod, "unregister_extra"):
            mod.unregister_extra()
    while _registered:
        bpy.utils.unregister_class(_registered.pop())
