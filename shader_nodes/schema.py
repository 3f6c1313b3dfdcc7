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
from dataclasses import field
from typing import Any, Callable, ClassVar, Self

from .kinds import Background, Choice, Colour, Flag, ImageSize, Int, Kind, Num, Text, Vector
from .texture_kind import Texture
from .values import (  # noqa: F401  (part of the schema: schema.LookError, schema.blender...)
    LookError,
    NprAnatomyError,
    blender,
    prefixed,
    set_if_changed,
)


@dataclasses.dataclass
class Nested(Kind):
    """A table of settings of another settings class."""

    cls: type
    section: str | None = None  # panel update section of the nested table (None: the parent's)
    where: str | None = None  # its name in config files and messages, if not the field's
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
        props = blender().props

        doc = self.doc or (self.cls.__doc__ or "").strip().split("\n")[0]
        return {name: props.PointerProperty(type=ctx.group(self.cls, self.section), description=doc)}

    def read(self, pg: Any, name: str) -> Any:
        return to_settings(getattr(pg, name), self.cls)

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        write_settings(getattr(pg, name), value, ctx)

    def draw(self, layout: Any, pg: Any, name: str) -> None:
        pass


@dataclasses.dataclass
class Items(Kind):
    """A list of tables of one settings class (levels, extra points).

    With a ``key`` (levels: "name") a table merges onto the default list item by item: an item
    with a known key changes that item, a new key adds one, ``enabled = false`` drops one; ``order``
    then sorts the list. Without a key a list replaces the default as a whole."""

    cls: type
    lo: int = 0
    hi: int = 32
    label: str | None = None
    doc: str = ""
    key: str | None = None
    order: Callable | None = None

    def merge(self, name: str, current: list, over: Any) -> Any:
        if self.key is None or not isinstance(over, (list, tuple)):
            return over
        if not over and self.lo > 0:  # merging nothing would keep the defaults: not what an empty list says
            raise LookError(
                f"{name}: an empty list: tables merge onto the default {name} by {self.key}, so it would "
                f'change nothing; list the ones to change, add or drop ({{ {self.key} = "...", '
                "enabled = false })"
            )
        out = [item.to_dict() for item in current]
        for i, item in enumerate(over):
            if not isinstance(item, dict) or not isinstance(item.get(self.key), str):
                raise LookError(
                    f"{name}[{i}]: each table needs a {self.key} (the {self.key} of the item to change, drop or add)"
                )
            item = dict(item)
            enabled = item.pop("enabled", True)
            if not isinstance(enabled, bool):
                raise LookError(f"{name}[{i}].enabled: expected true or false, got {enabled!r}")
            found = [j for j, d in enumerate(out) if d[self.key] == item[self.key]]
            if found and not enabled:
                out.pop(found[0])
            elif found:
                out[found[0]] = merge_tables(out[found[0]], item)
            elif enabled:
                out.append(merge_tables(self.cls().to_dict(), item))
        return sorted(out, key=self.order) if self.order else out

    def difference(self, value: list, default: list | None) -> list | None:
        """The tables that make ``value`` from ``default`` (None: no difference)."""
        if self.key is None:
            return None if value == default else value
        base = {d[self.key]: d for d in default or ()}
        out = []
        for item in value:
            d = difference(item, base.get(item[self.key], self.cls().to_dict()), self.cls)
            if item[self.key] not in base or d:
                out.append({self.key: item[self.key], **d})
        names = {item[self.key] for item in value}
        out += [{self.key: k, "enabled": False} for k in base if k not in names]
        return out or None

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, (list, tuple)) or not self.lo <= len(value) <= self.hi:
            what = "levels" if name == "levels" else "items"
            got = f"{len(value)}" if isinstance(value, (list, tuple)) else repr(value)[:80]
            raise LookError(f"{name}: expected {self.lo} to {self.hi} {what}, got {got}")
        item_kind = Nested(self.cls)
        return [item_kind.check(f"{name}[{i}]", item) for i, item in enumerate(value)]

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        doc = getattr(self, "doc", "") or (self.cls.__doc__ or "").strip().split("\n")[0]
        return {name: props.CollectionProperty(type=ctx.group(self.cls, None), description=doc)}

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


def items(cls: type, factory: Callable = list, lo: int = 0, hi: int = 32, doc: str = "", **kw) -> Any:
    return _f(factory, Items(cls, lo, hi, doc=doc, **kw), factory=True)


def image_size(default: Callable, doc: str = "Image width and height in pixels") -> Any:
    return _f(default, ImageSize(doc=doc), factory=True)


def background(default: str = "TRANSPARENT") -> Any:
    return _f(default, Background())


def kinds(cls) -> list:
    """(name, kind) of every declared field of settings class ``cls``, in order (cached)."""
    out = _kinds_cache.get(cls)
    if out is None:
        out = _kinds_cache[cls] = [
            (f.name, f.metadata["kind"]) for f in dataclasses.fields(cls) if "kind" in f.metadata
        ]
    return out


_kinds_cache: dict = {}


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


def merge_tables(base: dict, over: dict) -> dict:
    """``over`` laid onto ``base``: nested tables merge key by key, everything else replaces."""
    out = dict(base)
    for key, value in over.items():
        out[key] = (
            merge_tables(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
        )
    return out


def from_dict(cls, data: Any, where: str = "") -> Any:
    """A validated ``cls`` from a table that holds only what differs from ``cls()``: every nested
    table merges onto the default it replaces (not onto its class's defaults), lists with a key merge
    item by item (``Items``). Unknown keys and bad values raise LookError naming them."""
    if not isinstance(data, dict):
        raise LookError(f"{where}: expected a table of settings, got {type(data).__name__}")
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise LookError(f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; known keys: {', '.join(names)}")
    obj = cls()
    declared = dict(kinds(cls))
    try:
        for key, value in data.items():
            kind, current = declared.get(key), getattr(obj, key)
            if isinstance(kind, Nested) and isinstance(value, dict) and isinstance(current, Settings):
                value = merge_tables(current.to_dict(), value)
            elif isinstance(kind, Items):
                value = kind.merge(key, current, value)
            setattr(obj, key, value)
        return validate(obj)
    except LookError as exc:
        raise prefixed(where, exc) from None


def difference(value: dict, default: dict, cls: type | None = None) -> dict:
    """The keys of ``value`` (a settings dict) that differ from ``default``, recursively: what a
    short config file holds. ``cls``: the settings class (for lists of tables that merge by key)."""
    declared = dict(kinds(cls)) if cls is not None else {}
    out = {}
    for key, v in value.items():
        d, kind = default.get(key), declared.get(key)
        if isinstance(kind, Items):
            diff = kind.difference(v, d)
            if diff is not None:
                out[key] = diff
        elif isinstance(v, dict) and isinstance(d, dict):
            sub = difference(v, d, kind.cls if isinstance(kind, Nested) else None)
            if sub:
                out[key] = sub
        elif v != d:
            out[key] = v
    return out


class Settings:
    """Mixin of every settings dataclass: validate, to_dict / from_dict, copy."""

    __dataclass_fields__: ClassVar[dict[str, Any]]  # declared for type checkers: every subclass is a dataclass

    def validate(self) -> Self:
        return validate(self)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def full_dict(self) -> dict:
        """Every setting, in the form ``from_dict`` reads back as this same value: ``to_dict`` plus, for
        a list merged by key (levels), ``enabled = false`` for each default item it does not have (a
        bare list would merge onto the defaults and keep them)."""
        data = self.to_dict()
        for name, kind in kinds(type(self)):
            if isinstance(kind, Items) and kind.key:
                keys = {item[kind.key] for item in data[name]}
                data[name] += [
                    {kind.key: d[kind.key], "enabled": False}
                    for d in type(self)().to_dict()[name]
                    if d[kind.key] not in keys
                ]
        return data

    @classmethod
    def from_dict(cls, data: Any, where: str = "") -> Any:
        return from_dict(cls, data, where)

    def copy(self) -> Any:
        return from_dict(type(self), self.full_dict())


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
