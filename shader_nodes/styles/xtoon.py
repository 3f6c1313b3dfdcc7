# SPDX-License-Identifier: GPL-3.0-or-later
"""XTOON: a 2D tone texture looked up at (n.l, depth) (dissertation figs. 16, 20, 23)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..image_files import LOOKUP
from ..schema import Settings, num, texture
from .base import Style

TEXTURES = ("warm_depth", "charcoal", "cool_warm", "banded")  # shipped in shader_nodes/textures
TEXTURE_NODE = "NPR XToon Texture"


@dataclass
class XToon(Settings):
    """2D tone texture looked up at (n.l, D); D = 1 - log(z/zmin)/log(zmax/zmin) from the depth z.

    ``texture``: one of the shipped textures (TEXTURES) or a path to an image file.
    ``tint``: 0 = the texture's colours, 1 = multiplied by the tissue colour.
    """

    texture: str = texture(
        "warm_depth",
        TEXTURES,
        "2D tone texture: x = n.l (light), y = depth (near at the top)",
        custom="Your own 2D tone texture (x: n.l, y: depth)",
    )
    tint: float = num(
        0.0, 0.0, 1.0, "0: the texture's colours; 1: multiplied by the tissue colour", label="Tissue tint"
    )


def build(b: Any, gi: Any, s: Any = None) -> Any:
    x = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0, clamp=True)
    y = b.math("MAXIMUM", gi.outputs["Depth"], 0.0, clamp=True)
    tex = b.node("ShaderNodeTexImage", TEXTURE_NODE, extension="EXTEND", interpolation=LOOKUP)
    b.feed(tex.inputs["Vector"], b.combine(x, y, 0.0))
    tinted = b.mix(1.0, tex.outputs["Color"], gi.outputs["Color"], blend="MULTIPLY")
    return b.mix(gi.outputs["Tint"], tex.outputs["Color"], tinted)


STYLE = Style(
    key="XTOON",
    build=build,
    params=XToon,
    attr="xtoon",
    images=lambda s: {TEXTURE_NODE: s.texture},
    # the depth it reads steps with EEVEE's slices: on a translucent level (a skin at opacity 0.25, CT head
    # 128², DRAFT) 16 render samples scored 0.3 dB under Cycles DRAFT, 32 samples 0.4 dB above
    eevee_samples=2.0,
    doc="X-Toon: a 2D tone texture looked up by light and depth",
)
