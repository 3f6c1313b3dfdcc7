# SPDX-License-Identifier: GPL-3.0-or-later
"""Level part: boundary and silhouette enhancement of the opacity (Ebert & Rheingans 2000, volume
illustration; Lum & Ma 2002).

Unlike the colour parts it scales the level's *opacity*, per sample, before the levels are mixed
(``level_opacity``):

- boundary enhancement: ``(1 - b) + b x g^k`` with g the normalised gradient magnitude (the
  ``gradient`` grid), b ``boundary_blend``, k ``boundary_power``: surfaces between tissues stay, the
  homogeneous inside clears;
- silhouette enhancement: ``(1 - s) + s x (1 - |n.v|)^k``: where the surface turns away from the
  viewer stays, the part facing the viewer clears (the "glass" look that keeps outlines).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..schema import Settings, draw_settings, flag, num
from .base import LevelPart, derived_values


@dataclass
class Enhancement(Settings):
    """Opacity scaled by the gradient magnitude (boundaries) and by 1 - |n.v| (silhouettes)."""

    boundary: bool = flag(
        False,
        "Keep the opacity at boundaries between tissues, clear it inside (by the gradient magnitude)",
        label="Boundary enhancement",
    )
    boundary_power: float = num(
        1.0,
        0.1,
        8.0,
        "Exponent of the gradient magnitude: higher keeps only the sharpest boundaries",
        label="Boundary power",
        soft=(0.25, 4.0),
    )
    boundary_blend: float = num(
        1.0, 0.0, 1.0, "How much of the enhancement is applied (0: none)", label="Boundary blend"
    )
    silhouette: bool = flag(
        False,
        "Keep the opacity where the surface turns away from the viewer, clear it "
        "where it faces the viewer (outlines of glass)",
        label="Silhouette enhancement",
    )
    silhouette_power: float = num(
        2.0, 0.1, 8.0, "Exponent of 1 - |n.v|: higher keeps only a thin rim", label="Silhouette power", soft=(0.25, 6.0)
    )
    silhouette_blend: float = num(
        1.0, 0.0, 1.0, "How much of the enhancement is applied (0: none)", label="Silhouette blend"
    )


def _values(e: Enhancement) -> dict:
    vals = derived_values(e, "Enhance")
    vals["Enhance Boundary Blend"] = e.boundary_blend if e.boundary else 0.0
    vals["Enhance Silhouette Blend"] = e.silhouette_blend if e.silhouette else 0.0
    return vals


def _factor(b, term, power, blend, clamp=False):
    """(1 - blend) + blend x term^power, clamped to 0..1 with ``clamp`` (term >= 0 and power > 0, so
    clamping the power is clamping the term): a power and a float mix, which Cycles removes at blend 1
    (each node is evaluated for every sample of the level: counted by bench/bench_work.py)."""
    return b.mix(blend, 1.0, b.math("POWER", term, power, clamp=clamp), data_type="FLOAT")


def opacity(b, values: dict, q: dict, e: Enhancement):
    """The level's opacity factor (a socket) from the shared quantities ``q`` and the part's value nodes."""
    factor = None
    if e.boundary:
        factor = _factor(
            b, q["Gradient"], values["Enhance Boundary Power"], values["Enhance Boundary Blend"], clamp=True
        )  # the gradient magnitude clamped to 0..1
    if e.silhouette:
        # 1 - |n.v| on a surface; 0 where there is none (inside homogeneous tissue the normals are the
        # directions of noise, not a silhouette: the glass stays clear inside)
        rim = b.math("SUBTRACT", q["Surface"], b.math("ABSOLUTE", q["NdotV"]), clamp=True)
        s = _factor(b, rim, values["Enhance Silhouette Power"], values["Enhance Silhouette Blend"])
        factor = s if factor is None else b.math("MULTIPLY", factor, s)
    return factor


def _draw(layout, pg):
    layout.prop(pg, "boundary")
    if pg.boundary:
        draw_settings(layout, pg, Enhancement, skip=("boundary", "silhouette", "silhouette_power", "silhouette_blend"))
    layout.prop(pg, "silhouette")
    if pg.silhouette:
        draw_settings(layout, pg, Enhancement, skip=("boundary", "boundary_power", "boundary_blend", "silhouette"))


PART = LevelPart(
    attr="enhancement",
    params=Enhancement,
    build=None,  # it acts on the opacity, not the colour
    active=lambda e: e.boundary or e.silhouette,
    structure=lambda e: f"b{int(e.boundary)}s{int(e.silhouette)}",
    box="Enhancement",
    values=_values,
    draw=_draw,
    prefix="Enhance",
    opacity=opacity,
)
