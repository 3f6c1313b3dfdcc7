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



def _registration():
    # the UI imports bpy: the package itself imports without it (the fast tests, scripts that only read)
    from .ui import registration

    return registration


def register() -> None:
    """Register the add-on with Blender (the extension's entry point; also for scripts and tests)."""
    _registration().register()


def unregister() -> None:
    _registration().unregister()
