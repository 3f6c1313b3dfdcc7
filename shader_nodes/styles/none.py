# SPDX-License-Identifier: GPL-3.0-or-later
"""NONE: unshaded, the transfer function's colour as it is."""

from __future__ import annotations

from .base import Style

STYLE = Style(
    key="NONE",
    build=lambda b, gi, s=None: gi.outputs["Color"],
    note="Unshaded: the transfer-function colour",
    doc="Unshaded: the transfer function's colour",
)
