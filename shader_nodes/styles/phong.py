# SPDX-License-Identifier: GPL-3.0-or-later
"""PHONG: ambient + diffuse (n.l) + specular (r.v)^shininess (dissertation fig. 12)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import Settings, num
from .base import Style
from .specular import add_specular


@dataclass
class Phong(Settings):
    ambient: float = num(0.3, 0.0, 2.0, "Light everywhere, as a fraction of the tissue colour")
    diffuse: float = num(0.75, 0.0, 2.0, "Weight of the diffuse term max(n.l, 0)")
    specular: float = num(0.25, 0.0, 2.0, "Weight of the white highlight")
    shininess: float = num(
        24.0, 1.0, 512.0, "Highlight exponent: higher = smaller, sharper highlight", soft=(1.0, 128.0)
    )


def build(b: Any, gi: Any, s: Any = None) -> Any:
    d = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0)
    k = b.math("MULTIPLY_ADD", d, gi.outputs["Diffuse"], gi.outputs["Ambient"])
    return add_specular(b, gi, b.vmath("SCALE", gi.outputs["Color"], scale=k))


STYLE = Style(
    key="PHONG", build=build, params=Phong, attr="phong", doc="Phong shading: ambient, diffuse and specular light"
)
