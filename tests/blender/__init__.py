# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender tier: tests that run under the ``bpy`` module, one folder per stage of the package."""
