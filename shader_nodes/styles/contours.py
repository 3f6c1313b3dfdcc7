# SPDX-License-Identifier: GPL-3.0-or-later
"""Level part: contours, darkening samples whose normal turns away from the viewer (|n.v| <= t),
optionally gated by the gradient magnitude (dissertation fig. 11).

Width mode ``ANGLE`` (the dissertation's): a fixed threshold t, so a line is wide where the surface
curves gently (a skull's vault) and thin where it curves tightly. ``PIXELS`` (Kindlmann et al. 2003):
t = sqrt(T k (2 - T k)), k the surface's curvature along the view direction (``curvature``, from the
derived curvature grids), T the width of ``width`` pixels at the sample's depth: on a sphere of radius
r the line then covers r - T < rho <= r whatever r is, a line of T.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..schema import Settings, choice, colour, draw_settings, flag, num
from .base import LevelPart, derived_values

WIDTH_MODES = ("ANGLE", "PIXELS")
PIXEL_SIZE = "NPR Pixel Size"     # (per unit of view depth, constant) of one pixel: drivers on the camera
LINE = "NPR Contour Line"         # in a level's group: the contour's weight (the group's "Line" output)


@dataclass
class Contours(Settings):
    """Darken samples whose normal turns away from the viewer: |n.v| <= threshold."""

    enabled: bool = flag(True, "Draw contour lines where the surface turns away from the viewer")
    width_mode: str = choice("ANGLE", WIDTH_MODES, "How wide the lines are", label="Width",
                             docs={"ANGLE": "Where |n.v| is below the threshold: wider where the surface curves "
                                            "gently, thinner where it curves tightly",
                                   "PIXELS": "A width in pixels everywhere, from the surface's curvature "
                                             "(computed once per scan, beside its grids)"})
    threshold: float = num(0.3, 0.0, 1.0, "Samples with |n.v| below this are on a contour: higher = wider lines")
    width: float = num(2.0, 0.25, 32.0, "Line width in pixels (width Pixels)", label="Width (px)",
                       soft=(0.5, 8.0), socket="Contour Width")
    color: tuple = colour((0.06, 0.04, 0.03), "Colour of the contour lines")
    strength: float = num(0.9, 0.0, 1.0, "Opacity of the contour lines")
    gradient_gate: float = num(0.12, 0.0, 1.0,
                               "Draw contours only where the gradient magnitude exceeds this (0: everywhere)",
                               socket="Contour Gate")


def _values(c: Contours) -> dict:
    vals = derived_values(c, "Contour")
    vals["Contour Strength"] = c.strength if c.enabled else 0.0
    return vals


def _gated(c: Contours) -> bool:
    return c.enabled and c.gradient_gate > 0


def _build(b, gi, col, c: Contours):
    # contours: |n.v| <= t, gated by the gradient magnitude (no lines in noisy soft tissue)
    ndv = gi.outputs["NdotV"]
    if c.width_mode == "PIXELS":   # |n.v| < t = sqrt(x (2 - x)), x = T k clamped to 0..1: (n.v)^2 < x (2 - x)
        x = b.math("MULTIPLY", b.math("MULTIPLY", gi.outputs["Contour Width"], gi.outputs["Pixel Size"]),
                   gi.outputs["View Curvature"], clamp=True)
        edge = b.math("LESS_THAN", b.math("MULTIPLY", ndv, ndv), b.math("MULTIPLY", x, b.math("SUBTRACT", 2.0, x)))
    else:
        edge = b.math("LESS_THAN", b.math("ABSOLUTE", ndv), gi.outputs["Contour Threshold"])
    if _gated(c):   # with gate 0 the gradient is not even computed
        gate = b.smoothstep(gi.outputs["Gradient"], gi.outputs["Contour Gate"],
                            b.math("ADD", gi.outputs["Contour Gate"], 0.1))
        edge = b.math("MULTIPLY", edge, gate)
    w = b.math("MULTIPLY", edge, gi.outputs["Contour Strength"], name=LINE)
    return b.mix(w, col, gi.outputs["Contour Color"])


def _draw(layout, pg):
    layout.row().prop(pg, "enabled", text="Contours")
    if pg.enabled:
        draw_settings(layout, pg, Contours, skip=("enabled", "threshold" if pg.width_mode == "PIXELS" else "width"))


def view_curvature(b: Any, diagonal: Any, off_diagonal: Any, v_obj: Any, ndotv: Any) -> Any:
    """k_v = v^T G v / (1 - (n.v)^2): the isosurface's curvature along the view direction (object units;
    G's components as two vectors, (xx, yy, zz) and (xy, xz, yz) (``curvature.COMPONENTS``), ``v_obj``
    the unit view direction in object space)."""
    sep = b.node("ShaderNodeSeparateXYZ")
    b.feed(sep.inputs[0], v_obj)
    vx, vy, vz = sep.outputs
    diag = b.vmath("DOT_PRODUCT", diagonal, b.vmath("MULTIPLY", v_obj, v_obj))
    cross = b.vmath("DOT_PRODUCT", off_diagonal, b.vmath("MULTIPLY", b.combine(vx, vx, vy), b.combine(vy, vz, vz)))
    q = b.math("MULTIPLY_ADD", cross, 2.0, diag)
    tangent = b.math("MAXIMUM", b.math("MULTIPLY_ADD", b.math("MULTIPLY", ndotv, ndotv), -1.0, 1.0), 1e-3)
    return b.math("DIVIDE", q, tangent)


def pixel_size(b: Any, view_z: Any, v_raw: Any) -> Any:
    """The width of one pixel at the sample, in object units: (a z + c) world units from ``PIXEL_SIZE``
    (the camera's drivers: a = 2 tan(fov / 2) / pixels for a perspective camera, c = ortho scale /
    pixels for an orthographic one), times |world -> object of a unit vector| (the object's scale)."""
    per = b.combine(0.0, 0.0, 0.0, name=PIXEL_SIZE)
    sep = b.node("ShaderNodeSeparateXYZ")
    b.feed(sep.inputs[0], per)
    world = b.math("MULTIPLY_ADD", view_z, sep.outputs[0], sep.outputs[1])
    return b.math("MULTIPLY", world, b.vmath("LENGTH", v_raw))


PART = LevelPart(attr="contours", params=Contours, build=_build, active=lambda c: c.enabled,
                 structure=lambda c: f"contours={int(c.enabled)}|gate={int(_gated(c))}|{c.width_mode}", box="Edges",
                 values=_values, draw=_draw, prefix="Contour")
