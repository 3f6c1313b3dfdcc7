# SPDX-License-Identifier: GPL-3.0-or-later
"""TWO_TONE: Gooch-style cool-to-warm shading (dissertation figs. 14, 17, 22)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import Settings, colour, num
from .base import Style
from .specular import add_specular


@dataclass
class TwoTone(Settings):
    """Gooch-style: mix(cool, warm, (1 + n.l) / 2) + specular, clamped to 1."""

    cool: tuple = colour((0.12, 0.25, 0.78), "Colour of the surfaces facing away from the light")
    warm: tuple = colour((0.98, 0.62, 0.18), "Colour of the surfaces facing the light")
    specular: float = num(0.25, 0.0, 2.0, "Weight of the white highlight")
    shininess: float = num(
        24.0, 1.0, 512.0, "Highlight exponent: higher = smaller, sharper highlight", soft=(1.0, 128.0)
    )


def build(b: Any, gi: Any, s: Any = None) -> Any:
    k = b.math("MULTIPLY_ADD", gi.outputs["NdotL"], 0.5, 0.5, clamp=True)
    return add_specular(b, gi, b.mix(k, gi.outputs["Cool"], gi.outputs["Warm"]))


STYLE = Style(
    key="TWO_TONE",
    build=build,
    params=TwoTone,
    attr="two_tone",
    doc="Two-tone (Gooch) shading: cool in shadow, warm in light",
)
