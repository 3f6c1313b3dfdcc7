# SPDX-License-Identifier: GPL-3.0-or-later
"""TOON: hard bands of n.l, one tone per band (dissertation figs. 13, 19, 21)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import LookError, Settings, vector
from .base import Style


@dataclass
class Toon(Settings):
    """Hard bands of n.l: a tone (multiplier of the tissue colour) per band.

    ``thresholds`` (1 to 4, ascending) split n.l into len+1 bands; ``tones`` holds one value per band.
    Defaults made to read in print (bench/bench_legibility.py: neighbouring bands at least 10 L*
    apart on the CT head, measured 14.5; the dissertation's [0.15, 0.35, 0.6, 0.85] / [0.3, 0.55,
    0.75, 0.9, 1.0] measured 8.8): under a headlight most of a surface faces the light, so the
    thresholds sit high in n.l, and the tones are about evenly spaced in lightness.
    """

    thresholds: list = vector(
        lambda: [0.35, 0.55, 0.72, 0.88],
        4,
        0.0,
        1.0,
        "n.l values where one tone band ends and the next begins (ascending)",
        count=("bands", 2, 5, -1),
        count_label="Tones",
        count_doc="Number of tones (bands of n.l)",
        socket="Threshold",
        pad=2.0,
    )
    tones: list = vector(
        lambda: [0.1, 0.22, 0.4, 0.65, 1.0],
        5,
        0.0,
        2.0,
        "Brightness of each band, darkest first (multiplies the tissue colour)",
        count=("bands", 2, 5, 0),
        count_label="Tones",
        count_doc="Number of tones (bands of n.l)",
        socket="Tone",
        first=0,
    )

    def rules(self) -> None:
        if self.thresholds != sorted(self.thresholds):
            raise LookError(f"thresholds: must ascend, got {self.thresholds!r}")
        if len(self.tones) != len(self.thresholds) + 1:
            raise LookError(f"tones: expected {len(self.thresholds) + 1} values (one per band), got {self.tones!r}")


def build(b: Any, gi: Any, s: Any = None) -> Any:
    d = b.math("MAXIMUM", gi.outputs["NdotL"], 0.0)
    k = gi.outputs["Tone 0"]
    for i in range(1, 5):
        step = b.math("GREATER_THAN", d, gi.outputs[f"Threshold {i}"])
        delta = b.math("SUBTRACT", gi.outputs[f"Tone {i}"], gi.outputs[f"Tone {i - 1}"])
        k = b.math("MULTIPLY_ADD", step, delta, k)
    return b.mix(1.0, b.vmath("SCALE", gi.outputs["Color"], scale=k), (0.0, 0.0, 0.0), blend="ADD", clamp=True)


STYLE = Style(key="TOON", build=build, params=Toon, attr="toon", doc="Toon shading: hard bands of light")
