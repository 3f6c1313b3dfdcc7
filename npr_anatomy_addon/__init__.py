# SPDX-License-Identifier: GPL-3.0-or-later
"""NPR Anatomy: non-photorealistic volume rendering of CT/MRI scans in Blender.

The same package runs as
1. part of the installed extension (`bl_ext.<repo>.npr_anatomy.npr_anatomy_addon`, registered by
   the extension's top-level `__init__.py`),
2. a plain package under pytest or scripts with the `bpy` module (repository root on `sys.path`),
3. `python -m npr_anatomy_addon ...` (see `__main__.py`).
`shader_nodes` is its sibling package in every case; `siblings` imports it (the one place).

Scripts use `npr_anatomy_addon.api` (`from npr_anatomy_addon import api`); the package itself
imports without `bpy`, the API and the UI import it when they are first used. The layout of the
stages: docs/developer/layout.md.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"


def __getattr__(name: str):
    """``npr_anatomy_addon.api`` without importing it first (PEP 562): the API imports bpy, so only
    when a script first asks for it (``from . import api`` here would ask this function again)."""
    if name == "api":
        return importlib.import_module(".api", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _registration():
    # the UI imports bpy: the package itself imports without it (the fast tests, scripts that only read)
    from .ui import registration

    return registration


def register() -> None:
    """Register the add-on with Blender (the extension's entry point; also for scripts and tests)."""
    _registration().register()


def unregister() -> None:
    _registration().unregister()
