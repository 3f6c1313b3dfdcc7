# SPDX-License-Identifier: GPL-3.0-or-later
"""Rendering: engine settings, quality presets, backgrounds, a still to a PNG that records how it was made."""

__all__ = ["eevee", "engine", "live"]
