# SPDX-License-Identifier: GPL-3.0-or-later
"""The field kinds of the schema (``schema``): one class per kind of value, each knowing how to
check (with the checks in ``values``), make the Blender property, read, write, draw and feed
node-group inputs. Blender is imported only inside the methods that make properties."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from . import values
from .values import blender


class Kind:
    """One kind of field. Subclasses override what differs; ``doc`` is the tooltip everywhere."""

    label: str | None = None
    doc: str = ""
    socket: str | bool | None = None  # node-group input name (None: derived, False: none)

    def check(self, name: str, value: Any) -> Any:
        return value

    def prop_args(self, name: str, update: Callable | None) -> dict[str, Any]:
        args: dict[str, Any] = {"name": self.label or values.label_of(name), "description": self.doc}
        if update is not None:
            args["update"] = update
        return args

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        raise NotImplementedError

    def read(self, pg: Any, name: str) -> Any:
        return getattr(pg, name)

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        values.set_if_changed(pg, name, value)

    def draw(self, layout: Any, pg: Any, name: str) -> None:
        layout.prop(pg, name)

    # node-group inputs (styles and level parts)
    def sockets(self, name: str, default: Any, prefix: str) -> list:
        return []

    def socket_values(self, name: str, value: Any, prefix: str) -> dict:
        return {}

    def socket_name(self, name: str, prefix: str) -> str:
        if isinstance(self.socket, str):
            return self.socket
        return f"{prefix} {values.label_of(name).title()}".strip() if prefix else values.label_of(name).title()


@dataclasses.dataclass
class Num(Kind):
    lo: float
    hi: float
    soft: tuple | None = None
    label: str | None = None
    doc: str = ""
    socket: str | bool | None = None

    def check(self, name: str, value: Any) -> Any:
        return values.number(name, value, self.lo, self.hi)

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        extra = {"subtype": "FACTOR"} if (self.lo, self.hi) == (0.0, 1.0) else {}
        if self.soft:
            extra.update(soft_min=self.soft[0], soft_max=self.soft[1])
        return {
            name: props.FloatProperty(
                default=default, min=self.lo, max=self.hi, **extra, **self.prop_args(name, update)
            )
        }

    def sockets(self, name: str, default: Any, prefix: str) -> list:
        return [] if self.socket is False else [(self.socket_name(name, prefix), "NodeSocketFloat", float(default))]

    def socket_values(self, name: str, value: Any, prefix: str) -> dict:
        return {} if self.socket is False else {self.socket_name(name, prefix): float(value)}


@dataclasses.dataclass
class Int(Kind):
    lo: int
    hi: int
    label: str | None = None
    doc: str = ""

    def check(self, name: str, value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, int) or not self.lo <= value <= self.hi:
            raise values.LookError(f"{name}: expected a whole number from {self.lo} to {self.hi}, got {value!r}")
        return value

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        return {name: props.IntProperty(default=default, min=self.lo, max=self.hi, **self.prop_args(name, update))}


@dataclasses.dataclass
class Colour(Kind):
    label: str | None = None
    doc: str = ""
    socket: str | bool | None = None

    def check(self, name: str, value: Any) -> Any:
        return values.colour_value(name, value)

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        return {
            name: props.FloatVectorProperty(
                default=default, size=3, min=0.0, max=1.0, subtype="COLOR", **self.prop_args(name, update)
            )
        }

    def read(self, pg: Any, name: str) -> Any:
        return tuple(getattr(pg, name))

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        values.set_if_changed(pg, name, list(value))

    def sockets(self, name: str, default: Any, prefix: str) -> list:
        return [] if self.socket is False else [(self.socket_name(name, prefix), "NodeSocketColor", tuple(default))]

    def socket_values(self, name: str, value: Any, prefix: str) -> dict:
        return {} if self.socket is False else {self.socket_name(name, prefix): tuple(value)}


@dataclasses.dataclass
class Flag(Kind):
    label: str | None = None
    doc: str = ""

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, bool):
            raise values.LookError(f"{name}: expected true or false, got {value!r}")
        return value

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        return {name: props.BoolProperty(default=default, **self.prop_args(name, update))}


def choice_label(c: str) -> str:
    return c.replace("_", "-").title().replace("-", " ").replace("Xtoon", "X-Toon")


@dataclasses.dataclass
class Choice(Kind):
    options: tuple
    label: str | None = None
    doc: str = ""
    docs: dict | None = None  # option -> tooltip
    # option -> the number a .blend stores for it, where options were added in front of older ones
    # (the default numbering is the option's index: a saved file would read a later option)
    numbers: dict | None = None

    def check(self, name: str, value: Any) -> Any:
        if value not in self.options:
            raise values.LookError(f"{name}: {value!r} is not one of {', '.join(self.options)}")
        return value

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        docs = self.docs or {}
        items = [
            (c, choice_label(c), docs.get(c, f"{self.label or values.label_of(name)}: {choice_label(c)}"))
            + ((self.numbers[c],) if self.numbers else ())
            for c in self.options
        ]
        return {name: props.EnumProperty(items=items, default=default, **self.prop_args(name, update))}


@dataclasses.dataclass
class Text(Kind):
    required: bool = False
    label: str | None = None
    doc: str = ""

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, str) or (self.required and not value):
            raise values.LookError(f"{name}: expected a {'non-empty ' if self.required else ''}string, got {value!r}")
        return value

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        return {name: props.StringProperty(default=default, **self.prop_args(name, update))}


@dataclasses.dataclass
class Vector(Kind):
    """Up to ``size`` numbers in [lo, hi] (at least ``min_len``).

    ``count`` = (name, min, max, shift): the panel keeps ``size`` values and an integer ``name``
    (min..max); the list holds its first name + shift. As node-group inputs: one socket per slot,
    ``socket`` + " " + (``first`` + slot), slots past the list's end set to ``pad`` (None: its last value).
    """

    size: int
    lo: float
    hi: float
    min_len: int = 1
    count: tuple | None = None
    first: int = 1
    pad: float | None = None
    as_tuple: bool = False
    label: str | None = None
    doc: str = ""
    count_label: str | None = None
    count_doc: str = ""
    socket: str | bool | None = None

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, (list, tuple)) or not self.min_len <= len(value) <= self.size:
            n = f"{self.size}" if self.min_len == self.size else f"{self.min_len} to {self.size}"
            raise values.LookError(f"{name}: expected {n} numbers, got {value!r}")
        vals = [values.number(name, v, self.lo, self.hi) for v in value]
        return tuple(vals) if self.as_tuple else vals

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        padded = list(default) + [default[-1]] * (self.size - len(default))
        out = {
            name: props.FloatVectorProperty(
                default=padded, size=self.size, min=self.lo, max=self.hi, **self.prop_args(name, update)
            )
        }
        if self.count:
            cname, clo, chi, shift = self.count
            args = dict(
                self.prop_args(cname, update),
                name=self.count_label or values.label_of(cname),
                description=self.count_doc,
            )
            out[cname] = props.IntProperty(default=len(default) - shift, min=clo, max=chi, **args)
        return out

    def read(self, pg: Any, name: str) -> Any:
        vals = list(getattr(pg, name))
        if self.count:
            cname, _, _, shift = self.count
            vals = vals[: getattr(pg, cname) + shift]
        return tuple(vals) if self.as_tuple else vals

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        values.set_if_changed(pg, name, list(value) + [value[-1]] * (self.size - len(value)))
        if self.count:
            cname, _, _, shift = self.count
            values.set_if_changed(pg, cname, len(value) - shift)

    def draw(self, layout: Any, pg: Any, name: str) -> None:
        if not self.count:
            layout.prop(pg, name)
            return
        cname, _, _, shift = self.count
        layout.prop(pg, cname)
        sub = layout.column(align=True)
        for i in range(getattr(pg, cname) + shift):
            sub.prop(pg, name, index=i, text=f"{(self.label or values.label_of(name)).rstrip('s')} {i + 1}")

    def sockets(self, name: str, default: Any, prefix: str) -> list:
        if self.socket is False:
            return []
        return [(s, "NodeSocketFloat", v) for s, v in self.socket_values(name, default, prefix).items()]

    def socket_values(self, name: str, value: Any, prefix: str) -> dict:
        if self.socket is False:
            return {}
        base = self.socket_name(name, prefix)
        pad = value[-1] if self.pad is None else self.pad
        vals = list(value) + [pad] * (self.size - len(value))
        return {f"{base} {i + self.first}": float(v) for i, v in enumerate(vals)}


@dataclasses.dataclass
class ImageSize(Kind):
    """[width, height] in pixels; also read from ``N`` (a square) or the text ``"WxH"`` / ``"N"``, as users
    type it (the one size parser: configs, plans and the command line's ``--size``)."""

    lo: int = 8
    hi: int = 16384
    label: str | None = None
    doc: str = "Image width and height in pixels"

    def check(self, name: str, value: Any) -> Any:
        return parse_image_size(name, value, self.lo, self.hi)

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        return {
            name: props.IntVectorProperty(
                default=default, size=2, min=self.lo, max=self.hi, **self.prop_args(name, update)
            )
        }

    def read(self, pg: Any, name: str) -> Any:
        return list(getattr(pg, name))

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        values.set_if_changed(pg, name, list(value))


def parse_image_size(name: str, value: Any, lo: int = 8, hi: int = 16384) -> list:
    """[width, height] from [w, h], N, "N" or "WxH" ("1024x768", "512"); LookError naming ``name``."""
    given = value
    if isinstance(value, str):
        parts = value.strip().lower().replace("×", "x").split("x")
        value = [int(v) if v.strip().isdigit() else v for v in parts] if 1 <= len(parts) <= 2 else value
        value = value * 2 if isinstance(value, list) and len(value) == 1 else value
    elif isinstance(value, int) and not isinstance(value, bool):
        value = [value, value]
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi for v in value)
    ):
        raise values.LookError(
            f"{name}: expected WxH or N (a square) in pixels, e.g. 1024x768 or 512 ({lo} to {hi}), got {given!r}"
        )
    return list(value)


@dataclasses.dataclass
class Background(Kind):
    """ "TRANSPARENT" or an (r, g, b) colour; in the panel a flag and a colour."""

    label: str | None = None
    doc: str = "Transparent background (for compositing), or a colour"

    def check(self, name: str, value: Any) -> Any:
        return value if value == "TRANSPARENT" else values.colour_value(name, value)

    def props(self, name: str, default: Any, update: Callable | None, ctx: Any) -> dict:
        props = blender().props

        upd: dict[str, Any] = {"update": update} if update else {}
        return {
            "transparent": props.BoolProperty(
                name="Transparent", default=True, **upd, description="Transparent background (for compositing)"
            ),
            "background_color": props.FloatVectorProperty(
                name="Background",
                default=(1.0, 1.0, 1.0),
                size=3,
                min=0.0,
                max=1.0,
                subtype="COLOR",
                **upd,
                description="Background colour of the image",
            ),
        }

    def read(self, pg: Any, name: str) -> Any:
        return "TRANSPARENT" if pg.transparent else tuple(pg.background_color)

    def write(self, pg: Any, name: str, value: Any, ctx: Any) -> None:
        values.set_if_changed(pg, "transparent", value == "TRANSPARENT")
        if value != "TRANSPARENT":
            values.set_if_changed(pg, "background_color", list(value))

    def draw(self, layout: Any, pg: Any, name: str) -> None:
        layout.prop(pg, "transparent")
        if not pg.transparent:
            layout.prop(pg, "background_color")
