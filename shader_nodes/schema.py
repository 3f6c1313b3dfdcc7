# SPDX-License-Identifier: GPL-3.0-or-later
"""The schema every setting is declared in: field kinds as objects.

A settings class is a dataclass whose fields are made by the functions below (``num``, ``colour``,
``flag``, ``choice``, ``vector``, ``text``, ``texture``, ``nested``, ``items``...). Each field carries
one :class:`Kind` object that knows everything about that kind of value, in one place:

- ``check``: validate and normalise a value (config files, scripts, the panel);
- ``props``: the Blender property (or properties) that hold it in the panel;
- ``read`` / ``write``: property -> value and value -> property;
- ``draw``: how the panel shows it;
- ``sockets`` / ``socket_values``: the node-group inputs a style or level part derives from it.

Plain Python: this module imports Blender only inside the methods that make or draw properties, so
the pure modules (looks, configs, transfer functions) and their fast tests run without ``bpy``.
It sits in ``shader_nodes`` (the lower layer) because the style registry is declared in it;
``npr_anatomy_addon`` builds on both and nothing here imports from it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from typing import Any, Callable


class NprAnatomyError(Exception):
    """Base class of the add-on's own, user-facing errors."""


class LookError(NprAnatomyError, ValueError):
    """A description (config file, dict, panel) has a bad key or value."""


def prefixed(prefix: str, exc: LookError) -> LookError:
    return LookError(f"{prefix}.{exc}" if prefix else str(exc))


def number(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf) -> float:
    if type(value) is float and lo <= value <= hi and -math.inf < value < math.inf:   # the common case, fast
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise LookError(f"{name}: expected a number, got {value!r}")
    if not lo <= value <= hi:
        raise LookError(f"{name}: {value!r} is out of range [{lo:g}, {hi:g}]")
    return float(value)


def colour_value(name: str, value: Any) -> tuple:
    if type(value) is tuple and len(value) == 3 and all(type(c) is float and 0.0 <= c <= 1.0 for c in value):
        return value   # the common case, fast
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise LookError(f"{name}: expected a colour of 3 components (r, g, b), got {value!r}")
    return tuple(number(name, c, 0.0, 1.0) for c in value)


def label_of(name: str) -> str:
    return name.replace("_", " ").capitalize()


def _same(current, value) -> bool:
    if hasattr(current, "__len__") and not isinstance(current, str):
        return [round(float(c), 7) for c in current] == [round(float(c), 7) for c in value]
    return current == value


def set_if_changed(pg: Any, name: str, value: Any) -> None:
    """Set a property only when it differs (each set fires an update and an undo step)."""
    if not _same(getattr(pg, name), value):
        setattr(pg, name, value)


# Imported here, after the helpers they use: the kinds module reads them from this module.
from .kinds import Background, Choice, Colour, Flag, ImageSize, Int, Kind, Num, Text, Texture, Vector  # noqa: E402


@dataclasses.dataclass
class Nested(Kind):
    """A table of settings of another settings class."""

    cls: type
    section: str | None = None     # panel update section of the nested table (None: the parent's)
    where: str | None = None       # its name in config files and messages, if not the field's
    label: str | None = None
    doc: str = ""

    def check(self, name: str, value: Any) -> Any:
        name = self.where or name
        if isinstance(value, dict):
            return from_dict(self.cls, value, name)
        if not isinstance(value, self.cls):
            raise LookError(f"{name}: expected a table of settings, got {value!r}")
        try:
            return validate(value)
        except LookError as exc:
            raise prefixed(name, exc) from None

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        from bpy.props import PointerProperty

        return {name: PointerProperty(type=ctx.group(self.cls, self.section))}

    def read(self, pg: Any, name: str) -> Any:
        return to_settings(getattr(pg, name), self.cls)

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        write_settings(getattr(pg, name), value, ctx)

    def draw(self, layout: Any, pg: Any, name: str) -> None:
        pass


@dataclasses.dataclass
class Items(Kind):
    """A list of tables of one settings class (levels, extra points)."""

    cls: type
    lo: int = 0
    hi: int = 32
    label: str | None = None
    doc: str = ""

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, (list, tuple)) or not self.lo <= len(value) <= self.hi:
            what = "levels" if name == "levels" else "items"
            raise LookError(f"{name}: expected {self.lo} to {self.hi} {what}, got {value!r}")
        item_kind = Nested(self.cls)
        return [item_kind.check(f"{name}[{i}]", item) for i, item in enumerate(value)]

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        from bpy.props import CollectionProperty

        return {name: CollectionProperty(type=ctx.group(self.cls, None))}

    def read(self, pg: Any, name: str) -> Any:
        return [to_settings(item, self.cls) for item in getattr(pg, name)]

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        coll = getattr(pg, name)
        while len(coll) > len(value):
            coll.remove(len(coll) - 1)
        while len(coll) < len(value):
            coll.add()
        for item, v in zip(coll, value):
            write_settings(item, v, ctx)

    def draw(self, layout: Any, pg: Any, name: str) -> None:
        pass

# --------------------------------------------------------------------------------------------
# Field declarations
# --------------------------------------------------------------------------------------------

def _f(default, kind: Kind, factory=False):
    meta = {"kind": kind}
    return field(default_factory=default, metadata=meta) if factory else field(default=default, metadata=meta)


def num(default: float, lo: float, hi: float, doc: str = "", **kw) -> Any:
    """A number field with its valid range (``soft``: the slider's range; ``socket``: node input)."""
    return _f(default, Num(lo, hi, doc=doc, **kw))


def integer(default: int, lo: int, hi: int, doc: str = "", **kw) -> Any:
    return _f(default, Int(lo, hi, doc=doc, **kw))


def colour(default: tuple, doc: str = "", **kw) -> Any:
    return _f(default, Colour(doc=doc, **kw))


def flag(default: bool, doc: str = "", **kw) -> Any:
    return _f(default, Flag(doc=doc, **kw))


def choice(default: str, options: tuple, doc: str = "", **kw) -> Any:
    return _f(default, Choice(tuple(options), doc=doc, **kw))


def text(default: str = "", doc: str = "", **kw) -> Any:
    return _f(default, Text(doc=doc, **kw))


def vector(factory: Callable, size: int, lo: float, hi: float, doc: str = "", **kw) -> Any:
    return _f(factory, Vector(size, lo, hi, doc=doc, **kw), factory=True)


def texture(default: str, options: tuple, doc: str = "", **kw) -> Any:
    return _f(default, Texture(tuple(options), doc=doc, **kw))


def nested(cls: type, factory: Callable | None = None, doc: str = "", **kw) -> Any:
    return _f(factory or cls, Nested(cls, doc=doc, **kw), factory=True)


def items(cls: type, factory: Callable = list, lo: int = 0, hi: int = 32, doc: str = "") -> Any:
    return _f(factory, Items(cls, lo, hi, doc=doc), factory=True)


def image_size(default: Callable, doc: str = "Image width and height in pixels") -> Any:
    return _f(default, ImageSize(doc=doc), factory=True)


def background(default: str = "TRANSPARENT") -> Any:
    return _f(default, Background())


def kinds(cls) -> list:
    """(name, kind) of every declared field of settings class ``cls``, in order (cached)."""
    out = _kinds_cache.get(cls)
    if out is None:
        out = _kinds_cache[cls] = [(f.name, f.metadata["kind"]) for f in dataclasses.fields(cls)
                                   if "kind" in f.metadata]
    return out


_kinds_cache: dict = {}


def kind_of(cls, name: str) -> Kind:
    return dict(kinds(cls))[name]


# --------------------------------------------------------------------------------------------
# Settings classes
# --------------------------------------------------------------------------------------------

def validate(obj: Any) -> Any:
    """Check and normalise every field of ``obj`` by its kind, then the class's own ``rules()``."""
    for name, kind in kinds(type(obj)):
        setattr(obj, name, kind.check(name, getattr(obj, name)))
    rules = getattr(obj, "rules", None)
    if rules is not None:
        rules()
    return obj


def from_dict(cls, data: Any, where: str = "") -> Any:
    """A validated ``cls`` from a table; unknown keys and bad values raise LookError naming them."""
    if not isinstance(data, dict):
        raise LookError(f"{where}: expected a table of settings, got {type(data).__name__}")
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise LookError(f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; known keys: {', '.join(names)}")
    obj = cls()
    for key, value in data.items():
        setattr(obj, key, value)
    try:
        return validate(obj)
    except LookError as exc:
        raise prefixed(where, exc) from None


class Settings:
    """Mixin of every settings dataclass: validate, to_dict / from_dict, copy."""

    def validate(self) -> Any:
        return validate(self)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str = "") -> Any:
        return from_dict(cls, data, where)

    def copy(self) -> Any:
        return from_dict(type(self), self.to_dict())


# --------------------------------------------------------------------------------------------
# Settings <-> Blender property groups (the Blender side calls these with its own ``ctx``)
# --------------------------------------------------------------------------------------------

def to_settings(pg: Any, cls: type) -> Any:
    """The settings ``cls`` with the values of property group ``pg`` (not validated)."""
    return cls(**{name: kind.read(pg, name) for name, kind in kinds(cls)})


def write_settings(pg: Any, data: Any, ctx: Any = None) -> None:
    """Write settings ``data`` into property group ``pg`` (only the values that differ)."""
    for name, kind in kinds(type(data)):
        kind.write(pg, name, getattr(data, name), ctx)


def make_props(cls, update: Callable | None, ctx: Any) -> dict:
    """Blender property annotations for every field of ``cls``."""
    defaults = cls()
    ann = {}
    for name, kind in kinds(cls):
        ann.update(kind.props(name, getattr(defaults, name), update, ctx))
    return ann


def draw_settings(layout: Any, pg: Any, cls: type, skip: tuple = ()) -> Any:
    """One row per field of ``cls`` (as declared) for its property group ``pg``."""
    col = layout.column()
    col.use_property_split = True
    col.use_property_decorate = True
    for name, kind in kinds(cls):
        if name not in skip:
            kind.draw(col, pg, name)
    return col


def docs(cls) -> dict:
    """name -> tooltip of every field of ``cls``."""
    return {name: kind.doc for name, kind in kinds(cls)}
