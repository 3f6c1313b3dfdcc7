# SPDX-License-Identifier: GPL-3.0-or-later
"""HATCHING: screen-space cross-hatching in the shadows (dissertation fig. 15)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import Settings, colour, num, vector
from .base import Style


@dataclass
class Hatching(Settings):
    """Screen-space cross-hatching: stroke layer k is drawn where n.l < thresholds[k].

    Layers run at angle, angle + 90, angle + 45 and angle - 45 degrees; spacing is in image pixels.
    """

    spacing: float = num(6.0, 2.0, 200.0, "Distance between hatching strokes, in image pixels", soft=(2.0, 40.0))
    angle: float = num(45.0, -360.0, 360.0, "Direction of the first stroke layer, degrees", soft=(-180.0, 180.0))
    width: float = num(0.35, 0.05, 0.95, "Stroke width as a fraction of the spacing")
    thresholds: list = vector(
        lambda: [0.6, 0.42, 0.26, 0.12],
        4,
        0.0,
        1.0,
        "Each stroke layer is drawn where n.l is below its threshold",
        count=("layers", 1, 4, 0),
        count_label="Layers",
        count_doc="Number of stroke layers (each drawn below its own n.l threshold)",
        socket="Hatch Threshold",
        pad=-1.0,
    )
    color: tuple = colour((0.08, 0.06, 0.05), "Ink colour of the strokes", socket="Ink")
    strength: float = num(0.85, 0.0, 1.0, "Opacity of the strokes", socket="Hatch Strength")


def build(b: Any, gi: Any, s: Any = None) -> Any:
    light = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0)
    sep = b.node("ShaderNodeSeparateXYZ")
    b.feed(sep.inputs[0], gi.outputs["Pixel"])
    strokes = None
    for j, offset in enumerate((0.0, 90.0, 45.0, -45.0)):
        ang = b.math("RADIANS", b.math("ADD", gi.outputs["Angle"], offset))
        u = b.math(
            "MULTIPLY_ADD",
            sep.outputs["X"],
            b.math("COSINE", ang),
            b.math("MULTIPLY", sep.outputs["Y"], b.math("SINE", ang)),
        )
        frac = b.math("FRACT", b.math("DIVIDE", u, gi.outputs["Spacing"]))
        line = b.math("LESS_THAN", frac, gi.outputs["Width"])
        active = b.math("LESS_THAN", light, gi.outputs[f"Hatch Threshold {j + 1}"])
        layer = b.math("MULTIPLY", line, active)
        strokes = layer if strokes is None else b.math("MAXIMUM", strokes, layer)
    w = b.math("MULTIPLY", strokes, gi.outputs["Hatch Strength"])
    return b.mix(w, gi.outputs["Color"], gi.outputs["Ink"])


# screen-space strokes need per-pixel evaluation: in EEVEE, froxels of 1-2 px; in Cycles twice the
# samples of a quality for its image quality (thin strokes alias: bench/bench_quality.py, hatched skull)
STYLE = Style(
    key="HATCHING",
    build=build,
    params=Hatching,
    attr="hatching",
    needs=frozenset({"pixel_exact"}),
    samples=2.0,
    doc="Cross-hatching strokes in the shadows (screen space)",
)
