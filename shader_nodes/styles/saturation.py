# SPDX-License-Identifier: GPL-3.0-or-later
"""Level part: saturation variation, the HSV saturation divided by a factor (dissertation figs. 17, 24)."""

from __future__ import annotations

from dataclasses import dataclass

from ..schema import Settings, draw_settings, flag, num
from .base import LevelPart


@dataclass
class Abstraction(Settings):
    """Saturation variation: HSV saturation divided by ``saturation_factor``."""

    saturation: bool = flag(
        False, "Desaturate this level's colours (context levels recede)", label="Saturation variation"
    )
    saturation_factor: float = num(
        2.0,
        1.0,
        100.0,
        "HSV saturation is divided by this",
        label="Factor",
        socket="Saturation Scale",
        soft=(1.0, 10.0),
    )


def _values(a: Abstraction) -> dict:
    return {"Saturation Scale": 1.0 / a.saturation_factor if a.saturation else 1.0}


def _build(b, gi, col, a: Abstraction):
    sep = b.node("ShaderNodeSeparateColor", mode="HSV")
    b.feed(sep.inputs[0], col)
    comb = b.node("ShaderNodeCombineColor", mode="HSV")
    b.feed(comb.inputs[0], sep.outputs[0])
    b.feed(comb.inputs[1], b.math("MULTIPLY", sep.outputs[1], gi.outputs["Saturation Scale"], clamp=True))
    b.feed(comb.inputs[2], sep.outputs[2])
    return comb.outputs[0]


def _draw(layout, pg):
    layout.prop(pg, "saturation")
    if pg.saturation:
        draw_settings(layout, pg, Abstraction, skip=("saturation",))


PART = LevelPart(
    attr="abstraction",
    params=Abstraction,
    build=_build,
    active=lambda a: a.saturation,
    structure=lambda a: f"saturation={int(a.saturation)}",
    box="Abstraction",
    values=_values,
    draw=_draw,
)
