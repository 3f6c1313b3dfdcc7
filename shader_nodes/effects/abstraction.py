# SPDX-License-Identifier: GPL-3.0-or-later
"""Image-space abstraction: Kuwahara (classic / anisotropic) or bilateral blur of the render."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import Settings, choice, num
from .base import POST_WHERE, Effect

METHODS = ("NONE", "KUWAHARA", "ANISOTROPIC_KUWAHARA", "BILATERAL")


@dataclass
class ImageAbstraction(Settings):
    """Kuwahara (classic / anisotropic, ``size`` px) or bilateral blur (``size`` px, colour
    ``threshold``) of the rendered image, where ``where`` says: ALL, FOCUS (the first level's
    pixels) or CONTEXT (the other levels')."""

    method: str = choice("NONE", METHODS, "Filter that flattens the rendered image's colours")
    size: float = num(6.0, 1.0, 50.0, "Filter size in pixels")
    threshold: float = num(0.1, 0.01, 1.0, "Bilateral: colour difference that still counts as one region")
    where: str = choice(
        "CONTEXT", POST_WHERE, "Where to apply it: everywhere, the focus level's pixels, or the context levels'"
    )


def build(c: Any, inp: Any, a: ImageAbstraction) -> Any:
    if a.method == "BILATERAL":
        f = c.node("CompositorNodeBilateralblur", "NPR Bilateral")
        f.inputs["Size"].default_value = int(round(a.size))
        f.inputs["Threshold"].default_value = a.threshold
        c.feed(f.inputs["Determinator"], inp.image)
    else:
        f = c.node("CompositorNodeKuwahara", "NPR Kuwahara")
        f.inputs["Type"].default_value = "Anisotropic" if a.method == "ANISOTROPIC_KUWAHARA" else "Classic"
        f.inputs["Size"].default_value = a.size
    c.feed(f.inputs["Image"], inp.image)
    return c.mix(inp.where(a.where), inp.image, f.outputs["Image"])


EFFECT = Effect(
    attr="abstraction",
    params=ImageAbstraction,
    title="Abstraction (image space)",
    icon="MOD_SMOOTH",
    build=build,
    aux_modes=lambda a: {"FOCUS_MASK"} if a.where != "ALL" else set(),
    hidden=lambda a: () if a.method == "BILATERAL" else ("threshold",),
)
