# SPDX-License-Identifier: GPL-3.0-or-later
"""The look as Blender properties, generated from the schema of ``look.py`` and ``config.py``.

Every field declared there with ``num / colour / flag / choice / vector / text`` becomes a property of
the same name, range and default, in a PropertyGroup per dataclass, all under ``Object.npr_anatomy``
(stored in the .blend, undoable, keyframeable). ``read`` turns the properties back into the
dataclasses, ``store`` writes dataclasses into them: the panel, the config files and the scripts share
one description and nothing is declared twice.

Editing a property applies the look to the scan's material at once (node values only; a style switch
rebuilds that level's group). Animated properties are re-applied on every frame change.
"""

from __future__ import annotations

import dataclasses
import json
import os
from contextlib import contextmanager

import bpy
from bpy.app.handlers import persistent
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, FloatVectorProperty,
                       IntProperty, IntVectorProperty, PointerProperty, StringProperty)

from . import scene as scene_mod
from . import shader_nodes
from .config import Camera, Illustration, Output
from .errors import NprAnatomyError
from .look import XTOON_TEXTURES, LevelStyle, Look, LookError, TFPoint

ROOT = "npr_anatomy"            # Object.npr_anatomy
CUSTOM_TEXTURE = "CUSTOM"

# Labels and tooltips where the field name alone does not say enough.
_LABELS = {
    "min_density": "Threshold", "gradient_gate": "Gradient gate", "opacity_scale": "Opacity scale",
    "saturation": "Saturation variation", "saturation_factor": "Factor", "level_blend": "Level blend",
    "headlight_offset": "Headlight offset", "tint": "Tissue tint", "bands": "Tones", "layers": "Layers",
}
_DOCS = {
    "min_density": "Densities from here up to the next denser level's threshold belong to this level",
    "gradient_gate": "Draw contours only where the gradient magnitude exceeds this (0: everywhere)",
    "opacity_scale": "Extinction per millimetre of a sample of opacity 1 (independent of voxel size)",
    "level_blend": "Width of the smooth transition between levels, in density",
    "headlight_offset": "Light direction offset from the view axis (right, up), in view distances",
    "saturation_factor": "HSV saturation is divided by this",
    "spacing": "Distance between hatching strokes, in image pixels",
    "width_ratio": "Difference of Gaussians: the outer Gaussian's width over the inner one's",
    "tint": "0: the texture's colours; 1: multiplied by the tissue colour",
    "light": "Name of the light object that lights the scan",
    "bands": "Number of tones (bands of n.l)",
    "layers": "Number of stroke layers (each drawn below its own n.l threshold)",
    "azimuth": "Orbit about the body axis from the view preset, degrees",
    "elevation": "Orbit upwards from the view preset, degrees",
    "zoom": "2 = twice as close",
    "dpi": "Print resolution stored in the image",
    "exr": "Also write a multilayer EXR: beauty, focus level only, context levels only, depth",
    "turntable": "Frames of a turntable orbiting the scan (numbered PNGs); 0 = one image",
    "preview": "With a turntable, also write an animated GIF preview",
}
_LABELS.update({"width_ratio": "Outer width ratio", "exr": "Multilayer EXR", "turntable": "Turntable frames", "preview": "GIF preview"})
_SOFT = {"opacity_scale": (0.0, 20.0), "saturation_factor": (1.0, 10.0), "spacing": (2.0, 40.0),
         "angle": (-180.0, 180.0), "shininess": (1.0, 128.0), "zoom": (0.3, 5.0), "dpi": (72.0, 1200.0)}
# Lists of settings tables, and what each item is.
_COLLECTIONS = {"extra_points": TFPoint, "levels": LevelStyle}

_suspended = [0]
_errors: dict = {}        # object name -> message of the last look that could not be applied
_item_cache: dict = {}    # keeps enum item strings alive (Blender requires it)
_generated: dict = {}     # dataclass -> PropertyGroup class
_previews = None
CLASSES: list = []


def label(name: str) -> str:
    return _LABELS.get(name) or name.replace("_", " ").capitalize()


@contextmanager
def suspended():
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
    return obj if isinstance(obj, bpy.types.Object) and scene_mod.scan_meta(obj) else None


def _parts(path: str):
    """What an edit of the property group at ``path`` touches in the material (None: all)."""
    look = ROOT + ".look"
    if path.startswith(look + ".transfer_function"):
        return {"tf"}
    if path.startswith(look + ".lighting"):
        return {"lighting"}
    if path.startswith(look + ".levels["):
        i = int(path[len(look) + 8:].split("]", 1)[0])
        return {("level", i), "weights"}
    if path == look:
        return {"weights"}
    return None


def _on_look(self, context):
    if not _suspended[0]:
        obj = _owner(self)
        if obj is not None:
            apply(obj, _parts(self.path_from_id()))


def _on_render(self, context):
    """Engine and quality are scene settings: the material does not depend on them."""
    if not _suspended[0]:
        obj = _owner(self)
        if obj is not None:
            look = read_look(obj)
            scene_mod.configure_render(context.scene, obj, look.render.quality, look.render.engine, look)


def _on_post(self, context):
    if not _suspended[0]:
        obj = _owner(self)
        if obj is not None:
            look = read_look(obj)
            apply(obj, look=look)      # the material gains or loses its auxiliary-image branch
            post_to_scene(context.scene, obj, look)


def _on_output(self, context):
    if not _suspended[0]:
        obj = _owner(self)
        if obj is not None:
            look = read_look(obj)
            if look.post.enabled:      # the stack composites a coloured background
                post_to_scene(context.scene, obj, look)


def post_to_scene(scene, obj, look: Look | None = None):
    """The object's image-space stack on the scene's compositor (or none)."""
    out = to_schema(getattr(obj, ROOT).output, Output)
    scene_mod.setup_post(scene, look or read_look(obj), out.background)


def _on_camera(self, context):
    if not _suspended[0]:
        obj = _owner(self)
        if obj is not None:
            frame(context.scene, obj)


_UPDATES = {"look": _on_look, "render": _on_render, "post": _on_post, "camera": _on_camera, "output": _on_output}


# --------------------------------------------------------------------------------------------
# Property groups from the schema
# --------------------------------------------------------------------------------------------

def _nested(f):
    if f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
        if dataclasses.is_dataclass(value):
            return type(value)
    return None


_field_cache: dict = {}


def _fields(cls):
    """(field, metadata, nested dataclass or None) of ``cls``, computed once."""
    out = _field_cache.get(cls)
    if out is None:
        out = _field_cache[cls] = [(f, f.metadata, _nested(f)) for f in dataclasses.fields(cls)]
    return out


def _xtoon_items(self, context):
    items = _item_cache.get("xtoon")
    if items is None:
        items = []
        for i, name in enumerate(XTOON_TEXTURES):
            icon = _previews[name].icon_id if _previews is not None and name in _previews else "IMAGE_DATA"
            items.append((name, name.replace("_", " ").capitalize(), f"Shipped X-Toon texture {name}", icon, i))
        items.append((CUSTOM_TEXTURE, "Image file", "Your own 2D tone texture (x: n.l, y: depth)", "FILE_IMAGE",
                      len(XTOON_TEXTURES)))
        _item_cache["xtoon"] = items
    return items


def _props_for(cls, section: str) -> dict:
    update = _UPDATES[section]
    upd = {"update": update} if update else {}
    defaults = cls()
    ann = {}
    for f in dataclasses.fields(cls):
        m, name, default = f.metadata, f.name, getattr(defaults, f.name)
        common = {"name": label(name), "description": _DOCS.get(name, ""), **upd}
        sub = _nested(f)
        if sub is not None:
            ann[name] = PointerProperty(type=make_group(sub, name if name in ("render", "post") else section))
        elif name in _COLLECTIONS:
            ann[name] = CollectionProperty(type=make_group(_COLLECTIONS[name], section))
        elif "range" in m:
            lo, hi = m["range"]
            extra = {"subtype": "FACTOR"} if (lo, hi) == (0.0, 1.0) else {}
            if name in _SOFT:
                extra.update(soft_min=_SOFT[name][0], soft_max=_SOFT[name][1])
            ann[name] = FloatProperty(default=default, min=lo, max=hi, **extra, **common)
        elif "int_range" in m:
            ann[name] = IntProperty(default=default, min=m["int_range"][0], max=m["int_range"][1], **common)
        elif m.get("colour"):
            ann[name] = FloatVectorProperty(default=default, size=3, min=0.0, max=1.0, subtype="COLOR", **common)
        elif m.get("flag"):
            ann[name] = BoolProperty(default=default, **common)
        elif "choices" in m:
            ann[name] = EnumProperty(items=[(c, c.replace("_", "-").title().replace("-", " ").replace("Xtoon", "X-Toon"),
                                             "") for c in m["choices"]], default=default, **common)
        elif "vector" in m:
            size, lo, hi = m["vector"]
            padded = list(default) + [default[-1]] * (size - len(default))
            ann[name] = FloatVectorProperty(default=padded, size=size, min=lo, max=hi, **common)
            if m["count"]:
                cname, clo, chi, shift = m["count"]
                ann[cname] = IntProperty(name=label(cname), description=_DOCS.get(cname, ""),
                                         default=len(default) - shift, min=clo, max=chi, **upd)
        elif m.get("text"):
            ann[name] = StringProperty(default=default, **common)
        elif "texture" in m:
            ann[name] = EnumProperty(items=_xtoon_items, default=0, **common)
            ann[name + "_path"] = StringProperty(name="Texture image", subtype="FILE_PATH", **upd,
                                                 description="Image file used when the texture is 'Image file'")
        elif cls is Output and name == "size":
            ann[name] = IntVectorProperty(name="Size", default=default, size=2, min=8, max=16384,
                                          description="Image width and height in pixels")
        elif cls is Output and name == "background":
            ann["transparent"] = BoolProperty(name="Transparent", default=True, **upd,
                                              description="Transparent background (for compositing)")
            ann["background_color"] = FloatVectorProperty(name="Background", default=(1.0, 1.0, 1.0), size=3,
                                                          min=0.0, max=1.0, subtype="COLOR", **upd)
        else:
            raise TypeError(f"{cls.__name__}.{name}: no property kind declared for this field")
    return ann


def make_group(cls, section: str):
    if cls not in _generated:
        ann = _props_for(cls, section)
        if cls is LevelStyle:
            ann["threshold_value"] = FloatProperty(
                name="Threshold", description="The level's threshold in the scan's original units",
                get=_threshold_get, set=_threshold_set)
        pg = type(f"NPR_ANATOMY_PG_{cls.__name__}", (bpy.types.PropertyGroup,),
                  {"__annotations__": ann, "schema": cls, "__doc__": cls.__doc__})
        _generated[cls] = pg
        CLASSES.append(pg)
    return _generated[cls]


def _mapping(obj):
    m = scene_mod.scan_meta(obj).get("mapping") or {"low": 0.0, "high": 1.0}
    return float(m["low"]), float(m["high"])


def _threshold_get(self):
    lo, hi = _mapping(self.id_data)
    return lo + self.min_density * (hi - lo)


def _threshold_set(self, value):
    lo, hi = _mapping(self.id_data)
    self.min_density = min(1.0, max(0.0, (value - lo) / (hi - lo)))


def _level_tabs(self, context):
    names = [(str(i), lv.name or f"Level {i + 1}", f"Style of level {lv.name}") for i, lv in enumerate(self.look.levels)]
    key = tuple(names)
    return _item_cache.setdefault(("tabs", key), names)


def _tab_get(self):
    return min(self.active_level, max(0, len(self.look.levels) - 1))


def _tab_set(self, value):
    self.active_level = value


def _root_class():
    ann = {
        "look": PointerProperty(type=make_group(Look, "look")),
        "camera": PointerProperty(type=make_group(Camera, "camera")),
        "output": PointerProperty(type=make_group(Output, "output")),
        "initialized": BoolProperty(default=False, options={"HIDDEN"}),
        "active_level": IntProperty(default=0, min=0, options={"HIDDEN"}),
        "level_tab": EnumProperty(name="Level", items=_level_tabs, get=_tab_get, set=_tab_set,
                                  description="Which level's style to edit"),
        "active_point": IntProperty(default=0, min=0, options={"HIDDEN"}),
        "output_path": StringProperty(name="Output", subtype="FILE_PATH", default="",
                                      description="PNG that Render Illustration writes (empty: the object's "
                                                  "name beside the .blend)"),
    }
    cls = type("NPR_ANATOMY_PG_Scan", (bpy.types.PropertyGroup,),
               {"__annotations__": ann, "__doc__": "NPR Anatomy settings of a scan object"})
    CLASSES.append(cls)
    return cls


ScanProps = _root_class()


# --------------------------------------------------------------------------------------------
# Properties <-> dataclasses
# --------------------------------------------------------------------------------------------

def to_schema(pg, cls):
    """The dataclass ``cls`` with the values of property group ``pg``."""
    values = {}
    for f, m, sub in _fields(cls):
        name = f.name
        if sub is not None:
            values[name] = to_schema(getattr(pg, name), sub)
        elif name in _COLLECTIONS:
            values[name] = [to_schema(item, _COLLECTIONS[name]) for item in getattr(pg, name)]
        elif "range" in m:
            values[name] = getattr(pg, name)
        elif m.get("colour"):
            values[name] = tuple(getattr(pg, name))
        elif "vector" in m:
            vals = list(getattr(pg, name))
            if m["count"]:
                cname, _, _, shift = m["count"]
                vals = vals[: getattr(pg, cname) + shift]
            values[name] = vals
        elif "texture" in m:
            value = getattr(pg, name)
            values[name] = getattr(pg, name + "_path") if value == CUSTOM_TEXTURE else value
        elif cls is Output and name == "size":
            values[name] = list(pg.size)
        elif cls is Output and name == "background":
            values[name] = "TRANSPARENT" if pg.transparent else tuple(pg.background_color)
        else:
            values[name] = getattr(pg, name)
    return cls(**values)


def from_schema(pg, data):
    """Write dataclass ``data`` into property group ``pg`` (only values that differ)."""
    cls = type(data)
    for f, m, sub in _fields(cls):
        name, value = f.name, getattr(data, f.name)
        if sub is not None:
            from_schema(getattr(pg, name), value)
        elif name in _COLLECTIONS:
            coll = getattr(pg, name)
            while len(coll) > len(value):
                coll.remove(len(coll) - 1)
            while len(coll) < len(value):
                coll.add()
            for item, v in zip(coll, value):
                from_schema(item, v)
        elif "vector" in m:
            size = m["vector"][0]
            vals = list(value) + [value[-1]] * (size - len(value))
            _set(pg, name, vals)
            if m["count"]:
                cname, _, _, shift = m["count"]
                _set(pg, cname, len(value) - shift)
        elif "texture" in m:
            if value in XTOON_TEXTURES:
                _set(pg, name, value)
            else:
                _set(pg, name + "_path", value)
                _set(pg, name, CUSTOM_TEXTURE)
        elif cls is Output and name == "size":
            _set(pg, name, list(value))
        elif cls is Output and name == "background":
            _set(pg, "transparent", value == "TRANSPARENT")
            if value != "TRANSPARENT":
                _set(pg, "background_color", list(value))
        else:
            _set(pg, name, list(value) if isinstance(value, tuple) else value)


def _set(pg, name, value):
    current = getattr(pg, name)
    if hasattr(current, "__len__") and not isinstance(current, str):
        if [round(float(c), 7) for c in current] == [round(float(c), 7) for c in value]:
            return
    elif current == value:
        return
    setattr(pg, name, value)


def _repair(look: Look) -> Look:
    """What dragging sliders can produce but the schema forbids, put right the obvious way:
    toon thresholds out of order are sorted; level thresholds keep their order; the last is 0."""
    for lv in look.levels:
        lv.toon.thresholds = sorted(lv.toon.thresholds)
    for i in range(1, len(look.levels)):
        prev = look.levels[i - 1].min_density
        if look.levels[i].min_density >= prev:
            look.levels[i].min_density = max(0.0, prev - 0.001)
    if look.levels:
        look.levels[-1].min_density = 0.0
    return look


def read_look(obj) -> Look:
    return _repair(to_schema(getattr(obj, ROOT).look, Look))


def read(obj) -> Illustration:
    """The object's illustration: its scan and import settings (from the import) and the panel's look."""
    from .look import ImportSettings

    meta = scene_mod.scan_meta(obj)
    p = getattr(obj, ROOT)
    imp = ImportSettings.from_dict(meta.get("settings", {}), "import")
    return Illustration(meta.get("source", ""), imp, read_look(obj), to_schema(p.camera, Camera),
                        to_schema(p.output, Output))


def store(obj, look: Look | None = None, camera: Camera | None = None, output: Output | None = None,
          apply_now: bool = True):
    """Write dataclasses into the object's properties (and apply the look once, at the end)."""
    p = getattr(obj, ROOT)
    with suspended():
        if look is not None:
            from_schema(p.look, look.copy().validate())
        if camera is not None:
            from_schema(p.camera, camera.validate())
        if output is not None:
            from_schema(p.output, output.validate())
        p.initialized = True
        p.active_level = min(p.active_level, len(p.look.levels) - 1)
    if apply_now:
        look = read_look(obj)
        apply(obj, look=look)
        scene = bpy.context.scene
        if look.post.enabled or scene_mod.aux_layers(scene):
            post_to_scene(scene, obj, look)


def ensure(obj):
    """Initialise the properties of a scan object made without them (e.g. by a script) from its material."""
    p = getattr(obj, ROOT)
    if p.initialized:
        return
    look = Look()
    mat = obj.data.materials[0] if obj.data.materials else None
    if mat is not None and shader_nodes.LOOK_KEY in mat:
        try:
            look = Look.from_dict(json.loads(mat[shader_nodes.LOOK_KEY]))
        except (LookError, ValueError):
            pass
    store(obj, look, Camera(), Output())


def apply(obj, parts=None, look: Look | None = None) -> bool:
    """Apply the properties' look (or ``look``, already read from them) to the material; False (and
    a message for the panel) if it can't. ``parts``: only what an edit touched (None: everything)."""
    if parts is not None and obj.name in _errors:
        parts = None   # the last edit failed: the material may lag behind in any part
    try:
        scene_mod.apply_look(obj, look or read_look(obj), parts)
    except (LookError, NprAnatomyError, ValueError, FileNotFoundError) as exc:
        _errors[obj.name] = str(exc)
        return False
    _errors.pop(obj.name, None)
    return True


def previews():
    """The add-on's preview collection (X-Toon textures, transfer-function plot); None if unregistered."""
    return _previews


def error(obj) -> str:
    return _errors.get(obj.name, "")


def frame(scene, obj):
    cam = to_schema(getattr(obj, ROOT).camera, Camera)
    return scene_mod.frame_camera(scene, obj, cam.view, azimuth=cam.azimuth, elevation=cam.elevation, zoom=cam.zoom)


def is_scan(obj) -> bool:
    return obj is not None and obj.type == "VOLUME" and bool(scene_mod.scan_meta(obj))


def _animated(obj) -> bool:
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return False
    try:
        from bpy_extras.anim_utils import action_get_channelbag_for_slot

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

def register_extra():
    global _previews
    import bpy.utils.previews

    _previews = bpy.utils.previews.new()
    for name in XTOON_TEXTURES:
        _previews.load(name, os.path.join(shader_nodes.TEXTURE_DIR, f"{name}.png"), "IMAGE")
    _item_cache.clear()
    bpy.types.Object.npr_anatomy = PointerProperty(type=ScanProps)
    bpy.app.handlers.frame_change_post.append(_on_frame_change)


def unregister_extra():
    global _previews
    if _on_frame_change in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.remove(_on_frame_change)
    del bpy.types.Object.npr_anatomy
    if _previews is not None:
        bpy.utils.previews.remove(_previews)
        _previews = None
    _item_cache.clear()
    _errors.clear()
