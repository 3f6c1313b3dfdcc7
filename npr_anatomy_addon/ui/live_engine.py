# SPDX-License-Identifier: GPL-3.0-or-later
"""The panel's *Live engine* switch: a scene property (saved in the .blend) that sets the scene for
live work in EEVEE or Cycles (``live.configure_live``)."""

from __future__ import annotations

import bpy
from bpy.props import EnumProperty

from ..core.errors import NprAnatomyError
from ..render import eevee, live
from . import props


def _scan(context):
    obj = context.active_object
    return obj if obj is not None and props.is_scan(obj) and obj.npr_anatomy.initialized else None


def apply_live(scene: bpy.types.Scene, obj: bpy.types.Object | None) -> None:
    """The scene's live settings, for ``obj``'s look as the panel holds it (none: the default look)."""
    look = props.read_look(obj) if obj is not None and obj.npr_anatomy.initialized else None
    live.configure_live(scene, obj, look=look)
    if obj is not None and look is not None:
        props.post_to_scene(scene, obj, look)


def _on_switch(self, context):
    try:
        apply_live(context.scene, _scan(context))
    except NprAnatomyError as exc:  # a look the panel cannot read: the scene keeps its engine
        print(f"NPR Anatomy: live engine: {exc}")


def draw(layout: bpy.types.UILayout, context: bpy.types.Context, obj: bpy.types.Object | None) -> None:
    """The switch, and what EEVEE's froxels cost the look's styles that they draw short of Cycles."""
    row = layout.row(align=True)
    row.label(text="Live engine")
    row.prop(context.scene, live.PROP, expand=True)
    if obj is not None and live.live_engine(context.scene) == "EEVEE" and obj.npr_anatomy.initialized:
        note = eevee.froxel_note(props.read_look(obj, validate=False))  # drawn while a look is edited
        if note:
            layout.label(text=note, icon="INFO")


CLASSES: list = []


def register_extra() -> None:
    setattr(
        bpy.types.Scene,
        live.PROP,
        EnumProperty(
            name="Live engine",
            items=live.ENGINES,
            default="EEVEE",
            update=_on_switch,
            description="The engine of the viewport's Material Preview and Rendered views, at the DRAFT preset; "
            "Render Illustration uses the look's own engine and quality",
        ),
    )


def unregister_extra() -> None:
    if hasattr(bpy.types.Scene, live.PROP):
        delattr(bpy.types.Scene, live.PROP)
