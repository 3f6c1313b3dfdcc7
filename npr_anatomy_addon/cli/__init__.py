# SPDX-License-Identifier: GPL-3.0-or-later
"""The command line (`python -m npr_anatomy_addon`, `blender_cli.py`): its arguments and commands."""

__all__ = ["commands", "parser"]
