# SPDX-License-Identifier: GPL-3.0-or-later
"""MATCAP: lit-sphere shading and style transfer functions (Sloan et al. 2001; Bruckner & Groller
2007).

A lit sphere is a picture of a shaded sphere. Each sample takes its colour where the sphere's normal
equals the sample's normal *as the camera sees it* (camera space: the sphere's right is the image's
right, whatever the camera's orbit), so the light, the material and the brush marks painted into the
sphere appear on the anatomy. The normal is turned towards the viewer first (a volume's normals point
out of the tissue, and the far side of a structure is seen from inside).

Up to three spheres across the level's densities make a style transfer function: sphere k is used alone
at position ``at[k]`` (0 = the level's threshold, 1 = the top of its range: ``filtered.level_range``,
so the positions mean the same on every scan the look is placed on) and blended linearly between. The
shipped spheres come from ``tools/make_matcaps.py``; any square image of a sphere works.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..image_files import LOOKUP
from ..schema import LookError, Settings, draw_settings, integer, num, texture, vector
from .base import Style

SPHERES = (
    "matcap_clay",
    "matcap_pencil",
    "matcap_ink_wash",
    "matcap_chalk_on_dark",
    "matcap_metal",
    "matcap_warm_cool",
)  # shipped in shader_nodes/textures (tools/make_matcaps.py)
MAX_SPHERES = 3
FIELDS = ("sphere", "sphere_2", "sphere_3")
CUSTOM = "Your own lit sphere: a square image of a shaded sphere (the picture's right = the image's right)"


def node_name(k: int) -> str:
    return f"NPR Lit Sphere {k + 1}"


def _sphere(default: str, which: str) -> Any:
    return texture(
        default,
        SPHERES,
        f"{which}: an image of a shaded sphere; each sample takes the colour where "
        "the sphere faces the way the sample's surface faces the camera",
        square=True,
        custom=CUSTOM,
    )


@dataclass
class Matcap(Settings):
    """Lit spheres looked up by the camera-space normal; up to three blended across the level's densities.

    ``at``: where each sphere is used alone, from 0 (the level's threshold) to 1 (the top of its range).
    ``tint``: 0 = the sphere's colours; 1 = multiplied by the tissue colour.
    """

    sphere: str = _sphere("matcap_clay", "Lit sphere (at the level's lowest densities)")
    spheres: int = integer(
        1,
        1,
        MAX_SPHERES,
        "How many lit spheres across the level's densities (2 or 3: a style transfer function)",
        label="Spheres",
    )
    sphere_2: str = _sphere("matcap_metal", "Second lit sphere")
    sphere_3: str = _sphere("matcap_chalk_on_dark", "Third lit sphere")
    at: list = vector(
        lambda: [0.0, 0.5, 1.0],
        3,
        0.0,
        1.0,
        "Where each sphere is used alone: 0 = the level's "
        "threshold, 1 = the top of its densities (blended linearly between)",
        min_len=3,
        socket="Sphere At",
    )
    tint: float = num(
        0.0,
        0.0,
        1.0,
        "0: the spheres' colours; 1: multiplied by the tissue colour",
        label="Tissue tint",
        socket="Sphere Tint",
    )

    def rules(self) -> None:
        used = self.at[: self.spheres]
        if any(b <= a for a, b in zip(used, used[1:])):
            raise LookError(f"at: the spheres' positions must rise, got {used!r}")


def build(b: Any, gi: Any, s: Matcap) -> Any:
    # n into camera space (a unit vector still: the camera's transform has no scale), turned to face the
    # viewer: (x, y) in -1..1 is the place on the sphere, (x, y) / 2 + 1/2 the image's; the turn and the
    # halving are one factor, +-1/2 (no normalising, no scaling of n: two nodes less per sample)
    cam = b.node("ShaderNodeVectorTransform", vector_type="VECTOR", convert_from="WORLD", convert_to="CAMERA")
    b.feed(cam.inputs[0], gi.outputs["Normal"])
    half = b.math("MULTIPLY_ADD", b.math("GREATER_THAN", gi.outputs["NdotV"], 0.0), 1.0, -0.5)
    uv = b.vmath("MULTIPLY_ADD", cam.outputs[0], half, b.combine(0.5, 0.5, 0.0))
    col = None
    for k in range(s.spheres):
        tex = b.node("ShaderNodeTexImage", node_name(k), extension="EXTEND", interpolation=LOOKUP)
        b.feed(tex.inputs["Vector"], uv)
        if col is None:
            col = tex.outputs["Color"]
        else:
            # (position - at) / (next at - at), clamped: a multiply-add whose factors are numbers per render
            # (the group's inputs, folded before rendering), cheaper per sample than a Map Range
            lo, hi = gi.outputs[f"Sphere At {k}"], gi.outputs[f"Sphere At {k + 1}"]
            inv = b.math("DIVIDE", 1.0, b.math("SUBTRACT", hi, lo))
            off = b.math("DIVIDE", lo, b.math("SUBTRACT", lo, hi))
            f = b.math("MULTIPLY_ADD", gi.outputs["Level Position"], inv, off, clamp=True)
            col = b.mix(f, col, tex.outputs["Color"])
    tinted = b.mix(1.0, col, gi.outputs["Color"], blend="MULTIPLY")
    return b.mix(gi.outputs["Sphere Tint"], col, tinted)


def _panel(layout: Any, pg: Any) -> None:
    skip = tuple(FIELDS[pg.spheres :]) + (() if pg.spheres > 1 else ("at",))
    draw_settings(layout, pg, Matcap, skip=skip)


STYLE = Style(
    key="MATCAP",
    build=build,
    params=Matcap,
    attr="matcap",
    images=lambda s: {node_name(k): getattr(s, FIELDS[k]) for k in range(s.spheres)},
    image_what="lit sphere",
    structure=lambda s: f"spheres={s.spheres}",
    panel=_panel,
    doc="Lit spheres (matcaps): shading and brush work painted on a sphere, "
    "a style transfer function across the level's densities",
)
