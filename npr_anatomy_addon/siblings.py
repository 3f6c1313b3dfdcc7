# SPDX-License-Identifier: GPL-3.0-or-later
"""The one place that finds ``shader_nodes``, this package's sibling.

The repository root is the extension: installed, both packages sit under Blender's extension package
(``bl_ext.<repo>.npr_anatomy.npr_anatomy_addon`` and ``...npr_anatomy.shader_nodes``); under pytest and
``python -m`` the root is on ``sys.path`` and both are top-level. A relative import cannot name a
sibling in both layouts, so every module of this package imports ``shader_nodes`` from here:

    from .siblings import schema, styles          # pure (no Blender)
    from .siblings import shader_nodes            # the package, for its Blender-facing modules

``shader_nodes`` is the lower layer (schema, style registry, node builders) and never imports this
package, so there is no cycle.
"""

from __future__ import annotations

import importlib
from typing import Any

_ROOT = __package__.rpartition(".")[0]


def sibling(name: str) -> Any:
    """Import ``shader_nodes`` (or one of its modules: ``sibling("shader_nodes.material")``)."""
    return importlib.import_module(f"{_ROOT}.{name}" if _ROOT else name)


shader_nodes = sibling("shader_nodes")
schema = sibling("shader_nodes.schema")
kinds = sibling("shader_nodes.kinds")
styles = sibling("shader_nodes.styles")


def nodes(module: str) -> Any:
    """A Blender-facing module of ``shader_nodes`` (imports ``bpy``): ``nodes("material")``."""
    return sibling(f"shader_nodes.{module}")
