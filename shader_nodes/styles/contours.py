# SPDX-License-Identifier: GPL-3.0-or-later
"""Level part: contours, darkening samples whose normal turns away from the viewer (|n.v| <= t),
optionally gated by the gradient magnitude (dissertation fig. 11).

Width mode ``ANGLE`` (the dissertation's): a fixed threshold t, so a line is wide where the surface
curves gently (a skull's vault) and thin where it curves tightly. ``PIXELS`` (Kindlmann et al. 2003):
t = sqrt(T k (2 - T k)), k the surface's curvature along the view direction (``curvature``, from the
derived curvature grids), T the width of ``width`` pixels at the sample's depth: on a sphere of radius
r the line then covers r - T < rho <= r whatever r is, a line of T.

The lines are drawn in the tissue's own opacity: on a translucent level a line is as faint as the
tissue, and what lies behind it shows through. ``ink`` makes them a stroke that hides it: the level's
opacity times 1 + INK x ink x the line's weight on the line (an opacity part, outside the group), so
on a level of opacity 0.05 an ink of 1 makes the line about as opaque as solid tissue.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import Settings, choice, colour, draw_settings, flag, num
from .base import LevelPart, derived_values

WIDTH_MODES = ("ANGLE", "PIXELS")
PIXEL_SIZE = "NPR Pixel Size"  # (per unit of view depth, constant) of one pixel: drivers on the camera
LINE = "NPR Contour Line"  # in a level's group: the contour's weight (the group's "Line" output)
INK = 20.0  # the opacity factor on a line of weight 1 at ink 1, minus 1


@dataclass
class Contours(Settings):
    """Darken samples whose normal turns away from the viewer: |n.v| <= threshold."""

    enabled: bool = flag(True, "Draw contour lines where the surface turns away from the viewer")
    width_mode: str = choice(
        "ANGLE",
        WIDTH_MODES,
        "How wide the lines are",
        label="Width",
        docs={
            "ANGLE": "Where |n.v| is below the threshold: wider where the surface curves "
            "gently, thinner where it curves tightly",
            "PIXELS": "A width in pixels everywhere, from the surface's curvature "
            "(computed once per scan, beside its grids)",
        },
    )
    threshold: float = num(0.3, 0.0, 1.0, "Samples with |n.v| below this are on a contour: higher = wider lines")
    width: float = num(
        2.0,
        0.25,
        32.0,
        "Line width in pixels (width Pixels)",
        label="Width (px)",
        soft=(0.5, 8.0),
        socket="Contour Width",
    )
    color: tuple = colour((0.06, 0.04, 0.03), "Colour of the contour lines")
    strength: float = num(0.9, 0.0, 1.0, "Opacity of the contour lines")
    gradient_gate: float = num(
        0.12,
        0.0,
        1.0,
        "Draw contours only where the gradient magnitude exceeds this (0: everywhere)",
        socket="Contour Gate",
    )
    ink: float = num(
        0.0,
        0.0,
        1.0,
        "How much the lines hide what lies behind them: 0 = drawn in the tissue's "
        "own opacity (faint on translucent tissue), 1 = an opaque stroke",
        socket="Contour Ink",
    )


def _values(c: Contours) -> dict:
    vals = derived_values(c, "Contour")
    vals["Contour Strength"] = c.strength if c.enabled else 0.0
    return vals


def _gated(c: Contours) -> bool:
    return c.enabled and c.gradient_gate > 0


def line_weight(b, get, c: Contours, name: str | None = None):
    """The line's weight at a sample (0..strength): ``get(socket name)`` gives the per-sample quantities
    (NdotV, Gradient, View Curvature, Pixel Size) and the part's values (Contour Threshold, ...), from a
    level group's inputs (the colour) or the material's value nodes (the ink)."""
    # contours: |n.v| <= t, gated by the gradient magnitude (no lines in noisy soft tissue)
    ndv = get("NdotV")
    if c.width_mode == "PIXELS":
        # |n.v| < sqrt(x (2 - x)), x = T k clamped to 0..1 (T the width in object units, k the curvature
        # along the view), is (1 - x)^2 < t with t = 1 - (n.v)^2, i.e. x > 1 - sqrt(t); with k = q / t (q:
        # "View Curvature", the curvature form along the view) that is T q > t - t^1.5 (and the clamps hold
        # by themselves: x >= 1 passes, x <= 0 fails), without a division or the clamps: 7 nodes per sample
        t = b.math("SUBTRACT", 1.0, b.math("MULTIPLY", ndv, ndv), clamp=True)
        rhs = b.math("SUBTRACT", t, b.math("POWER", t, 1.5))
        lhs = b.math("MULTIPLY", b.math("MULTIPLY", get("Contour Width"), get("Pixel Size")), get("View Curvature"))
        edge = b.math("GREATER_THAN", lhs, rhs)
    else:
        edge = b.math("LESS_THAN", b.math("ABSOLUTE", ndv), get("Contour Threshold"))
    if _gated(c):  # with gate 0 the gradient is not even computed
        gate = b.smoothstep(get("Gradient"), get("Contour Gate"), b.math("ADD", get("Contour Gate"), 0.1))
        edge = b.math("MULTIPLY", edge, gate)
    return b.math("MULTIPLY", edge, get("Contour Strength"), name=name)


def _build(b, gi, col, c: Contours):
    w = line_weight(b, lambda s: gi.outputs[s], c, name=LINE)
    return b.mix(w, col, gi.outputs["Contour Color"])


def _inked(c: Contours) -> bool:
    return c.enabled and c.ink > 0


def _ink(b, values: dict, q: dict, c: Contours):
    """The level's opacity factor on its lines: 1 + INK x ink x the line's weight."""
    w = line_weight(b, lambda s: values[s] if s in values else q[s], c)
    return b.math("MULTIPLY_ADD", w, b.math("MULTIPLY", values["Contour Ink"], INK), 1.0)


def _draw(layout, pg):
    layout.row().prop(pg, "enabled", text="Contours")
    if pg.enabled:
        draw_settings(layout, pg, Contours, skip=("enabled", "threshold" if pg.width_mode == "PIXELS" else "width"))


def view_curvature(b: Any, diagonal: Any, off_diagonal: Any, v_raw: Any) -> Any:
    """q = u^T G u, u the view direction taken to object space unnormalised (``v_raw``, of length 1/s for
    an object of scale s): s^2 q / (1 - (n.v)^2) is the isosurface's curvature k along the view direction
    in object units (G's components as two vectors, (xx, yy, zz) and (xy, xz, yz):
    ``curvature.COMPONENTS``). ``line_weight`` compares q itself, with ``pixel_size``'s s folded in, so
    neither the normalising nor the division is done per sample."""
    sep = b.node("ShaderNodeSeparateXYZ")
    b.feed(sep.inputs[0], v_raw)
    vx, vy, vz = sep.outputs
    diag = b.vmath("DOT_PRODUCT", diagonal, b.vmath("MULTIPLY", v_raw, v_raw))
    cross = b.vmath("DOT_PRODUCT", off_diagonal, b.vmath("MULTIPLY", b.combine(vx, vx, vy), b.combine(vy, vz, vz)))
    return b.math("MULTIPLY_ADD", cross, 2.0, diag)


def pixel_size(b: Any, view_z: Any, scale: Any) -> Any:
    """The width of one pixel at the sample in object units, times s^2 (``view_curvature``'s
    normalisation): (a z + c) world units from ``PIXEL_SIZE`` (the camera's drivers: a = 2 tan(fov / 2) /
    pixels for a perspective camera, c = ortho scale / pixels for an orthographic one), over s (world to
    object), times s^2: (a s) z + c s, one node per sample (``scale``, s, is a number per render)."""
    per = b.combine(0.0, 0.0, 0.0, name=PIXEL_SIZE)
    sep = b.node("ShaderNodeSeparateXYZ")
    b.feed(sep.inputs[0], per)
    return b.math(
        "MULTIPLY_ADD", view_z, b.math("MULTIPLY", sep.outputs[0], scale), b.math("MULTIPLY", sep.outputs[1], scale)
    )


PART = LevelPart(
    attr="contours",
    params=Contours,
    build=_build,
    active=lambda c: c.enabled,
    structure=lambda c: f"contours={int(c.enabled)}|gate={int(_gated(c))}|{c.width_mode}",
    box="Edges",
    values=_values,
    draw=_draw,
    prefix="Contour",
    opacity=_ink,
    opacity_active=_inked,
)
