# SPDX-License-Identifier: GPL-3.0-or-later
"""The Phong specular term (r.v)^shininess x specular, added to a colour: shared by the styles
that have a highlight (Phong, two-tone)."""

from __future__ import annotations

from typing import Any


def add_specular(b: Any, gi: Any, base: Any) -> Any:
    r = b.math("MAXIMUM", gi.outputs["RdotV"], 0.0)
    s = b.math("MULTIPLY", b.math("POWER", r, gi.outputs["Shininess"]), gi.outputs["Specular"])
    return b.mix(1.0, base, b.combine(s, s, s), blend="ADD", clamp=True)
