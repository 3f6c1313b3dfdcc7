# SPDX-License-Identifier: GPL-3.0-or-later
"""The look as Blender properties, generated from the schema.

Every settings class (look, camera, output) becomes a PropertyGroup with one property per field of
the same name, range, default and tooltip, made by the field's kind (``shader_nodes.kinds``), all
under ``Object.npr_anatomy`` (stored in the .blend, undoable, keyframeable). ``read`` turns the
properties back into the settings, ``store`` writes settings into them: the panel, the config files
and the scripts share one description and nothing is declared twice.

Editing a property applies the look to the scan's material at once (node values only; a style switch
rebuilds that level's group). Animated properties are re-applied on every frame change.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import bpy
import bpy.utils.previews
from bpy.app.handlers import persistent
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty
from bpy_extras.anim_utils import action_get_channelbag_for_slot

from ..core.errors import NprAnatomyError
from ..io.import_settings import ImportSettings
from ..look.illustration import Camera, Illustration, Output
from ..look.levels import LevelStyle
from ..look.model import Look, LookError
from ..render import framing, live
from ..scene import compositor, scan_object
from ..scene.scan_object import is_scan, scan_info
from ..siblings import handle as names
from ..siblings import schema, styles
from ..siblings.blender import images

ROOT = "npr_anatomy"  # Object.npr_anatomy
CUSTOM_TEXTURE = schema.Texture.CUSTOM

_suspended = [0]
_errors: dict = {}  # object name -> message of the last look that could not be applied
_item_cache: dict = {}  # keeps enum item strings alive (Blender requires it)
_generated: dict = {}  # settings class -> PropertyGroup class
_previews = None
CLASSES: list = []


@contextmanager
def suspended() -> Iterator[None]:
    """Write properties without applying the look after each one."""
    _suspended[0] += 1
    try:
        yield
    finally:
        _suspended[0] -= 1


# --------------------------------------------------------------------------------------------
# Update callbacks
# --------------------------------------------------------------------------------------------


def _owner(pg):
    obj = pg.id_data
    return obj if isinstance(obj, bpy.types.Object) and scan_info(obj) else None


def _parts(path: str):
    """What an edit of the property group at ``path`` touches in the material (None: all)."""
    look = ROOT + ".look"
    if path == look + ".transfer_function":
        return {"tf", "weights"}  # shift and stretch (on this group) move the level thresholds too
    if path.startswith(look + ".transfer_function"):
        return {"tf"}
    if path.startswith(look + ".lighting"):
        return {"lighting"}
    if path.startswith(look + ".levels["):
        i = int(path[len(look) + 8 :].split("]", 1)[0])
        return {("level", i), "weights"}
    if path == look:
        return {"weights"}
    return None


def _edited(fn):
    """An update callback that runs for scan objects only, and not while properties are stored."""

    def update(self, context):
        if not _suspended[0]:
            obj = _owner(self)
            if obj is not None:
                try:
                    fn(self, context, obj)
                except NprAnatomyError as exc:  # the panel shows it (props.error)
                    _errors[obj.name] = str(exc)

    return update


@_edited
def _on_look(self, context, obj):
    apply(obj, _parts(self.path_from_id()))


@_edited
def _on_render(self, context, obj):
    """Engine and quality are the illustration's (Render Illustration sets them); the scene keeps its live
    engine, set again for the look (a style drawn in pixels, a sample factor; a quality that denoises may add
    the compositor's alpha denoising, or take it away)."""
    look = read_look(obj)
    live.configure_live(context.scene, obj, look=look)
    post_to_scene(context.scene, obj, look)


@_edited
def _on_post(self, context, obj):
    look = read_look(obj)
    apply(obj, look=look)  # the material gains or loses its auxiliary-image branch
    post_to_scene(context.scene, obj, look)


@_edited
def _on_output(self, context, obj):
    look = read_look(obj)
    if look.post.enabled:  # the stack composites a coloured background
        post_to_scene(context.scene, obj, look)


@_edited
def _on_camera(self, context, obj):
    frame(context.scene, obj)


_UPDATES = {"look": _on_look, "render": _on_render, "post": _on_post, "camera": _on_camera, "output": _on_output}


def post_to_scene(scene: bpy.types.Scene, obj: bpy.types.Object, look: Look | None = None) -> None:
    """The object's image-space stack on the scene's compositor (or none)."""
    out = schema.to_settings(getattr(obj, ROOT).output, Output)
    compositor.setup_post(scene, look or read_look(obj), out.background)


# --------------------------------------------------------------------------------------------
# Property groups from the schema
# --------------------------------------------------------------------------------------------


class _Context:
    """What the kinds ask of the Blender side while making properties."""

    def __init__(self, section: str):
        self.section = section

    def group(self, cls, section):
        return make_group(cls, section or self.section)

    @staticmethod
    def texture_items(options, custom):
        def items(self, context):
            cached = _item_cache.get(("texture", options))
            if cached is None:
                cached = []
                for i, name in enumerate(options):
                    icon = _previews[name].icon_id if _previews is not None and name in _previews else "IMAGE_DATA"
                    cached.append((name, name.replace("_", " ").capitalize(), f"Shipped image {name}", icon, i))
                cached.append((CUSTOM_TEXTURE, "Image file", custom, "FILE_IMAGE", len(options)))
                _item_cache[("texture", options)] = cached
            return cached

        return items


def _threshold_get(self):
    return scan_info(self.id_data).to_units(self.min_density)


def _threshold_set(self, value):
    self.min_density = scan_info(self.id_data).to_density(value)


def make_group(cls, section: str) -> type:
    """The PropertyGroup class of settings class ``cls`` (made once)."""
    if cls not in _generated:
        ann = schema.make_props(cls, _UPDATES[section], _Context(section))
        if cls is LevelStyle:
            ann["threshold_value"] = FloatProperty(
                name="Threshold",
                description="The level's threshold in the scan's original units",
                get=_threshold_get,
                set=_threshold_set,
            )
        pg = type(
            f"NPR_ANATOMY_PG_{cls.__name__}",
            (bpy.types.PropertyGroup,),
            {"__annotations__": ann, "schema": cls, "__doc__": cls.__doc__},
        )
        _generated[cls] = pg
        CLASSES.append(pg)
    return _generated[cls]


def _level_tabs(self, context):
    names_ = [
        (str(i), lv.name or f"Level {i + 1}", f"Style of level {lv.name}") for i, lv in enumerate(self.look.levels)
    ]
    return _item_cache.setdefault(("tabs", tuple(names_)), names_)


def _tab_get(self):
    return min(self.active_level, max(0, len(self.look.levels) - 1))


def _tab_set(self, value):
    self.active_level = value


def _root_class():
    ann = {
        "look": PointerProperty(
            type=make_group(Look, "look"),
            description="The look: transfer function, levels, lighting, render and image effects",
        ),
        "camera": PointerProperty(
            type=make_group(Camera, "camera"), description="The view the illustration is rendered from"
        ),
        "output": PointerProperty(type=make_group(Output, "output"), description="Image size and extra outputs"),
        "initialized": BoolProperty(default=False, options={"HIDDEN"}),
        "active_level": IntProperty(default=0, min=0, options={"HIDDEN"}),
        "level_tab": EnumProperty(
            name="Level", items=_level_tabs, get=_tab_get, set=_tab_set, description="Which level's style to edit"
        ),
        "active_point": IntProperty(default=0, min=0, options={"HIDDEN"}),
        "output_path": StringProperty(
            name="Output",
            subtype="FILE_PATH",
            default="",
            description="PNG that Render Illustration writes (empty: the object's name beside the .blend)",
        ),
    }
    cls = type(
        "NPR_ANATOMY_PG_Scan",
        (bpy.types.PropertyGroup,),
        {"__annotations__": ann, "__doc__": "NPR Anatomy settings of a scan object"},
    )
    CLASSES.append(cls)
    return cls


ScanProps = _root_class()


# --------------------------------------------------------------------------------------------
# Properties <-> settings
# --------------------------------------------------------------------------------------------


def _repair(look: Look) -> Look:
    """What dragging sliders can produce but the schema forbids, put right the obvious way:
    toon thresholds out of order are sorted; level thresholds keep their order; the last is 0."""
    for lv in look.levels:
        lv.toon.thresholds = sorted(lv.toon.thresholds)
    density = [lv for lv in look.levels if not lv.labels]  # label levels' thresholds do not apply
    for prev, lv in zip(density, density[1:]):
        if lv.min_density >= prev.min_density:
            lv.min_density = max(0.0, prev.min_density - 0.001)
    if density:
        density[-1].min_density = 0.0
    return look


def read_look(obj: bpy.types.Object, validate: bool = True) -> Look:
    """The panel's look, validated (the panel is where it enters; LookError if it is not valid).
    ``validate=False``: as it is, for drawing (the panel draws whatever state the user is in)."""
    look = _repair(schema.to_settings(getattr(obj, ROOT).look, Look))
    return look.validate() if validate else look


def read_illustration(obj: bpy.types.Object) -> Illustration:
    """The object's illustration: its scan and import settings (from the import) and the panel's look."""
    info = scan_info(obj)
    p = getattr(obj, ROOT)
    imp = ImportSettings.from_dict(info.settings, "import")
    return Illustration(
        info.source,
        imp,
        read_look(obj),
        schema.to_settings(p.camera, Camera).validate(),
        schema.to_settings(p.output, Output).validate(),
        labels=info.label_sources.get("labels", ""),
    )


def store(
    obj: bpy.types.Object,
    look: Look | None = None,
    camera: Camera | None = None,
    output: Output | None = None,
    apply_now: bool = True,
) -> None:
    """Write settings into the object's properties (and apply the look once, at the end)."""
    p = getattr(obj, ROOT)
    with suspended():
        for pg, value in ((p.look, look), (p.camera, camera), (p.output, output)):
            if value is not None:
                schema.write_settings(pg, value.copy())
        p.initialized = True
        p.active_level = min(p.active_level, len(p.look.levels) - 1)
    if apply_now:
        look = read_look(obj)
        apply(obj, look=look)
        scene = bpy.context.scene
        if look.post.enabled or compositor.aux_layers(scene):
            post_to_scene(scene, obj, look)


def ensure(obj: bpy.types.Object) -> None:
    """Initialise the properties of a scan object made without them (e.g. by a script) from its material."""
    p = getattr(obj, ROOT)
    if p.initialized:
        return
    look = Look()
    mat = obj.data.materials[0] if obj.data.materials else None
    if mat is not None and names.LOOK_KEY in mat:
        try:
            look = Look.from_dict(json.loads(mat[names.LOOK_KEY]))
        except (LookError, ValueError):
            pass
    store(obj, look, Camera(), Output())


def apply(obj: bpy.types.Object, parts: set | None = None, look: Look | None = None) -> bool:
    """Apply the properties' look (or ``look``, already read from them) to the material; False (and
    a message for the panel) if it can't. ``parts``: only what an edit touched (None: everything)."""
    if parts is not None and obj.name in _errors:
        parts = None  # the last edit failed: the material may lag behind in any part
    try:
        scan_object.apply_look(obj, look or read_look(obj), parts, validated=True)
    except (LookError, NprAnatomyError, ValueError, FileNotFoundError) as exc:
        _errors[obj.name] = str(exc)
        return False
    _errors.pop(obj.name, None)
    return True


def previews() -> Any:
    """The add-on's preview collection (X-Toon textures, transfer-function plot); None if unregistered."""
    return _previews


def error(obj: bpy.types.Object) -> str:
    return _errors.get(obj.name, "")


def frame(scene: bpy.types.Scene, obj: bpy.types.Object) -> bpy.types.Object:
    return framing.frame_illustration(scene, obj, read_illustration(obj))


def _animated(obj) -> bool:
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return False
    try:
        bag = action_get_channelbag_for_slot(ad.action, ad.action_slot)
        curves = bag.fcurves if bag is not None else []
    except (ImportError, AttributeError):
        curves = getattr(ad.action, "fcurves", [])
    return any(fc.data_path.startswith(ROOT + ".") for fc in curves)


@persistent
def _on_frame_change(scene, depsgraph=None):
    """Keyframed look properties: the animation system sets them without update callbacks."""
    for obj in scene.objects:
        if obj.type == "VOLUME" and getattr(obj, ROOT).initialized and _animated(obj):
            apply(obj)


# --------------------------------------------------------------------------------------------


def register_extra() -> None:
    global _previews
    _previews = bpy.utils.previews.new()
    for name in styles.SHIPPED_IMAGES:
        _previews.load(name, os.path.join(images.TEXTURE_DIR, f"{name}.png"), "IMAGE")
    _item_cache.clear()
    bpy.types.Object.npr_anatomy = PointerProperty(type=ScanProps)
    bpy.app.handlers.frame_change_post.append(_on_frame_change)


def unregister_extra() -> None:
    global _previews
    if _on_frame_change in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.remove(_on_frame_change)
    del bpy.types.Object.npr_anatomy
    if _previews is not None:
        bpy.utils.previews.remove(_previews)
        _previews = None
    _item_cache.clear()
    _errors.clear()


__all__ = [
    "ROOT",
    "CUSTOM_TEXTURE",
    "read_illustration",
    "read_look",
    "store",
    "ensure",
    "apply",
    "error",
    "frame",
    "is_scan",
    "previews",
    "post_to_scene",
    "suspended",
    "make_group",
]
