# SPDX-License-Identifier: GPL-3.0-or-later
"""The texture field kind of the schema: a shipped texture's name or the user's image file (in the panel
the shipped textures' icons, or a path and a preview of the image the material loaded). Blender is
imported only inside the methods that make properties and draw."""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Callable

from . import values
from .kinds import Kind
from .values import blender


@dataclasses.dataclass
class Texture(Kind):
    """A shipped texture's name (``options``) or a path to the user's image file (``square``: it
    must be square; ``custom``: the panel's tooltip for "Image file")."""

    options: tuple
    label: str | None = None
    doc: str = ""
    square: bool = False
    custom: str = "Your own image file"

    CUSTOM = "CUSTOM"

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, str) or not value:
            raise values.LookError(f"{name}: expected one of {', '.join(self.options)} or an image path, got {value!r}")
        return value

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        args = self.prop_args(name, update)
        upd: dict[str, Any] = {"update": update} if update else {}
        return {
            name: props.EnumProperty(items=ctx.texture_items(self.options, self.custom), default=0, **args),
            name + "_path": props.StringProperty(
                name="Texture image",
                subtype="FILE_PATH",
                description="Image file used when the texture is 'Image file'",
                **upd,
            ),
        }

    def read(self, pg: Any, name: str) -> Any:
        value = getattr(pg, name)
        return getattr(pg, name + "_path") if value == self.CUSTOM else value

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        if value in self.options:
            values.set_if_changed(pg, name, value)
        else:
            values.set_if_changed(pg, name + "_path", value)
            values.set_if_changed(pg, name, self.CUSTOM)

    def draw(self, layout: Any, pg: Any, name: str) -> None:
        layout.template_icon_view(pg, name, show_labels=True, scale=5.0)
        if getattr(pg, name) == self.CUSTOM:
            layout.prop(pg, name + "_path")
            img = _loaded_image(getattr(pg, name + "_path"))
            if img is not None:  # the user's image, as the material uses it
                img.preview_ensure()
                layout.template_icon(icon_value=img.preview.icon_id, scale=5.0)


def _loaded_image(path: str) -> Any:
    """The image datablock the material loaded from ``path`` (None if none)."""
    bpy = blender()
    if not path:
        return None
    full = os.path.normpath(bpy.path.abspath(path))
    return next(
        (im for im in bpy.data.images if im.filepath and os.path.normpath(bpy.path.abspath(im.filepath)) == full), None
    )
