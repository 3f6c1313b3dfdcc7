# SPDX-License-Identifier: GPL-3.0-or-later
"""The checks every field kind makes of a value, the error that names what is wrong, and setting a
property only when it changes. Pure (no Blender)."""

from __future__ import annotations

import math
from typing import Any


class NprAnatomyError(Exception):
    """Base class of the add-on's own, user-facing errors."""


class LookError(NprAnatomyError, ValueError):
    """A description (config file, dict, panel) has a bad key or value."""


def prefixed(prefix: str, exc: LookError) -> LookError:
    return LookError(f"{prefix}.{exc}" if prefix else str(exc))


def number(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf) -> float:
    if type(value) is float and lo <= value <= hi and -math.inf < value < math.inf:  # the common case, fast
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise LookError(f"{name}: expected a number, got {value!r}")
    if not lo <= value <= hi:
        raise LookError(f"{name}: {value!r} is out of range [{lo:g}, {hi:g}]")
    return float(value)


def colour_value(name: str, value: Any) -> tuple:
    if type(value) is tuple and len(value) == 3 and all(type(c) is float and 0.0 <= c <= 1.0 for c in value):
        return value  # the common case, fast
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


def blender() -> Any:
    """``bpy``, imported when first needed: the schema, the field kinds and the looks built on them are
    pure and load without Blender; only making, drawing or reading Blender properties needs it."""
    import bpy  # Blender only when a property is made or drawn: the schema itself loads without it

    return bpy
