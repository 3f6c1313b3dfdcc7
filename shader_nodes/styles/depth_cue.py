# SPDX-License-Identifier: GPL-3.0-or-later
"""Level part: depth cueing and the cool-far / warm-near colour shift (Ebert & Rheingans 2000, volume
illustration).

Both read the shared ``Far`` (0 at the near side of the scan's bounding sphere, 1 at its far side,
linear in the distance from the camera), so they span the scan's own depth whatever its size or the
camera distance:

- depth cueing: the colour moves towards ``cue_color`` (the background, usually) by
  ``cue_strength x far``: far structures recede;
- colour shift: the colour is multiplied by a tint that runs from ``cool`` (far) to ``warm`` (near),
  blended in by ``shift_strength``: the painter's aerial perspective.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..schema import Settings, colour, draw_settings, flag, num
from .base import LevelPart, derived_values


@dataclass
class DepthCue(Settings):
    """Depth cueing towards a colour, and a cool-far / warm-near tint."""

    cue: bool = flag(
        False, "Fade this level towards the cue colour with distance from the camera", label="Depth cueing"
    )
    cue_color: tuple = colour(
        (1.0, 1.0, 1.0), "The colour far samples fade towards (usually the background)", label="Cue colour"
    )
    cue_strength: float = num(
        0.7, 0.0, 1.0, "How far the farthest samples go towards the cue colour", label="Cue strength"
    )
    shift: bool = flag(False, "Tint near samples warm and far ones cool", label="Warm near, cool far")
    warm: tuple = colour((1.0, 0.86, 0.7), "The tint of the nearest samples")
    cool: tuple = colour((0.7, 0.8, 1.0), "The tint of the farthest samples")
    shift_strength: float = num(0.8, 0.0, 1.0, "How much of the tint is applied", label="Shift strength")


def _values(d: DepthCue) -> dict:
    vals = derived_values(d, "Depth")
    # the shift's strength folded into its two tints (mix(s, 1, mix(D, cool, warm)) = mix(D, cool', warm')
    # with cool' = mix(s, 1, cool)): one node less per sample
    s = d.shift_strength if d.shift else 0.0
    for name in ("warm", "cool"):
        vals[f"Depth {name.title()}"] = tuple(1.0 - s + s * c for c in getattr(d, name)[:3])
    vals["Depth Cue Strength"] = d.cue_strength if d.cue else 0.0
    vals["Depth Shift Strength"] = s
    return vals


def _build(b, gi, col, d: DepthCue):
    far = gi.outputs["Far"]
    if d.shift:  # times the tint, its strength folded in (``_values``)
        col = b.vmath("MULTIPLY", col, b.mix(far, gi.outputs["Depth Warm"], gi.outputs["Depth Cool"]))
    if d.cue:  # towards the cue colour by strength x far
        col = b.mix(b.math("MULTIPLY", far, gi.outputs["Depth Cue Strength"]), col, gi.outputs["Depth Cue Color"])
    return col


def _draw(layout, pg):
    layout.prop(pg, "cue")
    if pg.cue:
        draw_settings(layout, pg, DepthCue, skip=("cue", "shift", "warm", "cool", "shift_strength"))
    layout.prop(pg, "shift")
    if pg.shift:
        draw_settings(layout, pg, DepthCue, skip=("cue", "cue_color", "cue_strength", "shift"))


PART = LevelPart(
    attr="depth_cue",
    params=DepthCue,
    build=_build,
    active=lambda d: d.cue or d.shift,
    structure=lambda d: f"cue={int(d.cue)}|shift={int(d.shift)}",
    box="Enhancement",
    values=_values,
    draw=_draw,
    prefix="Depth",
)
