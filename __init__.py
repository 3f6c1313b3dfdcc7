# SPDX-License-Identifier: GPL-3.0-or-later
"""Entry point of the installed extension: the repository root is the extension package.

The code lives in ``npr_anatomy_addon/`` (operators, import pipeline) and ``shader_nodes/`` (node tree
builders); see the developer section of README.md.
"""

from .npr_anatomy_addon import register, unregister  # noqa: F401
