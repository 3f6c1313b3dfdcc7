# SPDX-License-Identifier: GPL-3.0-or-later
"""Level part: contours, darkening samples whose normal turns away from the viewer (|n.v| <= t),
optionally gated by the gradient magnitude (dissertation fig. 11)."""

from __future__ import annotations

from dataclasses import dataclass

from ..schema import Settings, colour, draw_settings, flag, num
from .base import LevelPart, derived_values


@dataclass
class Contours(Settings):
    """Darken samples whose normal turns away from the viewer: |n.v| <= threshold."""

    enabled: bool = flag(True, "Draw contour lines where the surface turns away from the viewer")
    threshold: float = num(0.3, 0.0, 1.0, "Samples with |n.v| below this are on a contour: higher = wider lines")
    color: tuple = colour((0.06, 0.04, 0.03), "Colour of the contour lines")
    strength: float = num(0.9, 0.0, 1.0, "Opacity of the contour lines")
    gradient_gate: float = num(0.12, 0.0, 1.0,
                               "Draw contours only where the gradient magnitude exceeds this (0: everywhere)",
                               socket="Contour Gate")


def _values(c: Contours) -> dict:
    vals = derived_values(c, "Contour")
    vals["Contour Strength"] = c.strength if c.enabled else 0.0
    return vals


def _gated(c: Contours) -> bool:
    return c.enabled and c.gradient_gate > 0


def _build(b, gi, col, c: Contours):
    # contours: |n.v| <= t, gated by the gradient magnitude (no lines in noisy soft tissue)
    edge = b.math("LESS_THAN", b.math("ABSOLUTE", gi.outputs["NdotV"]), gi.outputs["Contour Threshold"])
    if _gated(c):   # with gate 0 the gradient grid is not even read
        gate = b.smoothstep(gi.outputs["Gradient"], gi.outputs["Contour Gate"],
                            b.math("ADD", gi.outputs["Contour Gate"], 0.1))
        edge = b.math("MULTIPLY", edge, gate)
    w = b.math("MULTIPLY", edge, gi.outputs["Contour Strength"])
    return b.mix(w, col, gi.outputs["Contour Color"])


def _draw(layout, pg):
    layout.row().prop(pg, "enabled", text="Contours")
    if pg.enabled:
        draw_settings(layout, pg, Contours, skip=("enabled",))


PART = LevelPart(attr="contours", params=Contours, build=_build, active=lambda c: c.enabled,
                 structure=lambda c: f"contours={int(c.enabled)}|gate={int(_gated(c))}", box="Edges",
                 values=_values, draw=_draw, prefix="Contour")
