# SPDX-License-Identifier: GPL-3.0-or-later
"""The style registry: every shading style and level part, one module each.

`STYLES` (key -> `base.Style`) and `PARTS` (the level parts in stack order) are the
only tables: the look's schema, the node groups, the panel and the benchmarks all read them.
Adding a style = one new module with a `STYLE` and a line in `_STYLE_MODULES`
(docs/developer/adding-a-style.md). Plain Python: importable without Blender.
"""

from __future__ import annotations

from ..schema import Texture, kinds
from . import contours, depth_cue, enhance, hatching, matcap, none, phong, saturation, toon, two_tone, xtoon
from .base import COMMON_INPUTS, LevelPart, Style

_STYLE_MODULES = (none, phong, toon, two_tone, hatching, xtoon, matcap)
STYLES: dict[str, Style] = {m.STYLE.key: m.STYLE for m in _STYLE_MODULES}
SHADING_STYLES = tuple(STYLES)
# Stack order inside a level: shading, then these (contours, saturation variation, depth cueing); the
# opacity part (boundary and silhouette enhancement) acts on the level's opacity, outside its group.
PARTS: tuple[LevelPart, ...] = (contours.PART, saturation.PART, depth_cue.PART, enhance.PART)
PARAMETERS = {s.attr: s.params for s in STYLES.values() if s.attr and s.params} | {p.attr: p.params for p in PARTS}
# every shipped image a style offers (shader_nodes/textures/NAME.png): the panel's previews
SHIPPED_IMAGES = tuple(
    dict.fromkeys(o for cls in PARAMETERS.values() for _n, k in kinds(cls) if isinstance(k, Texture) for o in k.options)
)

__all__ = ["COMMON_INPUTS", "PARAMETERS", "PARTS", "SHADING_STYLES", "SHIPPED_IMAGES", "STYLES", "LevelPart", "Style"]
