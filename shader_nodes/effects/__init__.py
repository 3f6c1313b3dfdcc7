# SPDX-License-Identifier: GPL-3.0-or-later
"""The image-space effect registry (one module each), in stack order: abstraction, then edges.
Plain Python; `shader_nodes.post` assembles the compositor tree from it."""

from __future__ import annotations

from . import abstraction, edges
from .base import POST_WHERE, Effect, Inputs

EFFECTS: tuple[Effect, ...] = (abstraction.EFFECT, edges.EFFECT)

__all__ = ["EFFECTS", "POST_WHERE", "Effect", "Inputs"]
