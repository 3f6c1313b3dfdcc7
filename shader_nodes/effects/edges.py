# SPDX-License-Identifier: GPL-3.0-or-later
"""Image-space edges: Sobel / Prewitt / difference of Gaussians on the image or an auxiliary image."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import Settings, choice, colour, num
from .base import POST_WHERE, Effect

METHODS = ("NONE", "SOBEL", "PREWITT", "DOG")
SOURCES = ("IMAGE", "DEPTH", "NORMAL", "FOCUS_MASK")


@dataclass
class ImageEdges(Settings):
    """Lines found in image space on ``source`` (the image, a depth image, a normal image, or the
    focus level's mask): Sobel / Prewitt gradient magnitude above ``threshold``, or a difference of
    Gaussians of widths ``width`` and ``width_ratio`` x ``width`` px; drawn in ``color`` where
    ``where`` says."""

    method: str = choice("NONE", METHODS, "Edge detector run on the rendered images")
    source: str = choice(
        "IMAGE", SOURCES, "Image the edges are found on: the render, its depth, its normals, or the focus level's mask"
    )
    width: float = num(1.0, 0.3, 10.0, "Difference of Gaussians: the inner Gaussian's width, pixels")
    width_ratio: float = num(
        1.6,
        1.1,
        5.0,
        "Difference of Gaussians: the outer Gaussian's width over the inner one's",
        label="Outer width ratio",
    )
    threshold: float = num(0.1, 0.0, 1.0, "Edge response above which a line is drawn")
    color: tuple = colour((0.05, 0.03, 0.02), "Colour of the lines")
    strength: float = num(1.0, 0.0, 1.0, "Opacity of the lines")
    where: str = choice(
        "ALL", POST_WHERE, "Where lines are drawn: everywhere, over the focus level, or over the context levels"
    )


def _response(c, src, e: ImageEdges):
    if e.method == "DOG":
        g1 = c.luminance(c.blur(src, e.width))
        g2 = c.luminance(c.blur(src, e.width_ratio * e.width))
        # > 0 on the dark side of an edge; x8 puts a unit step's response near 0.5-1, like
        # Sobel's, so one threshold scale serves both
        return c.math("MULTIPLY", c.math("SUBTRACT", g2, g1), 8.0)
    f = c.node("CompositorNodeFilter", "NPR Edge Filter")
    f.inputs["Type"].default_value = e.method.capitalize()
    c.feed(f.inputs["Image"], src)
    return c.luminance(f.outputs["Image"])


def build(c: Any, inp: Any, e: ImageEdges) -> Any:
    src = {"IMAGE": inp.beauty, "DEPTH": inp.aux, "NORMAL": inp.aux, "FOCUS_MASK": inp.mask_image}[e.source]
    ramp = c.node("ShaderNodeMapRange", "NPR Edge Threshold", clamp=True)
    c.feed(ramp.inputs["Value"], _response(c, src, e))
    ramp.inputs["From Min"].default_value = e.threshold
    ramp.inputs["From Max"].default_value = e.threshold + 0.05
    line = c.math("MULTIPLY", ramp.outputs["Result"], e.strength)
    w = inp.where(e.where)
    if w != 1.0:
        line = c.math("MULTIPLY", line, w)
    ink = c.node("CompositorNodeSetAlpha", "NPR Line Colour")
    ink.inputs["Image"].default_value = (*e.color, 1.0)
    ink.inputs["Type"].default_value = "Apply Mask"
    c.feed(ink.inputs["Alpha"], line)
    over = c.node("CompositorNodeAlphaOver", "NPR Lines")
    c.feed(over.inputs["Background"], inp.image)
    c.feed(over.inputs["Foreground"], ink.outputs["Image"])
    return over.outputs["Image"]


def _aux(e: ImageEdges) -> set:
    need = {"FOCUS_MASK"} if e.where != "ALL" else set()
    return need | ({e.source} if e.source != "IMAGE" else set())


EFFECT = Effect(
    attr="edges",
    params=ImageEdges,
    title="Edges (image space)",
    icon="MOD_EDGESPLIT",
    build=build,
    aux_modes=_aux,
    hidden=lambda e: () if e.method == "DOG" else ("width", "width_ratio"),
)
