# SPDX-License-Identifier: GPL-3.0-or-later
"""What an image-space effect is, for the registry (plain Python, no Blender).

An effect is its settings class, the compositor nodes it adds (``build``), which auxiliary images
it needs (focus mask, depth, normal) and what the panel shows for it.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from ..schema import draw_settings

POST_WHERE = ("ALL", "FOCUS", "CONTEXT")


@dataclasses.dataclass
class Inputs:
    """What an effect's ``build`` works on: the image so far, the render layers' outputs, and
    ``where(w)``: the mask (1.0, or a socket) for ALL / FOCUS / CONTEXT."""

    image: object
    beauty: object
    aux: object | None
    mask_image: object | None
    where: Callable


@dataclasses.dataclass(frozen=True)
class Effect:
    attr: str  # the PostStack field
    params: type
    title: str
    icon: str
    build: Callable  # (compositor builder, Inputs, settings) -> image socket
    aux_modes: Callable  # settings -> set of "FOCUS_MASK" / "DEPTH" / "NORMAL"
    hidden: Callable  # settings -> fields the panel leaves out (besides the method)

    def enabled(self, settings: Any) -> bool:
        return settings.method != "NONE"

    def draw(self, layout: Any, pg: Any) -> None:
        box = layout.box()
        box.label(text=self.title, icon=self.icon)
        box.prop(pg, "method", text="")
        if pg.method != "NONE":
            draw_settings(box, pg, self.params, skip=("method", *self.hidden(pg)))
