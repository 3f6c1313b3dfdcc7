# SPDX-License-Identifier: GPL-3.0-or-later
"""Image files a look names (the X-Toon tone texture and every future image field): a look from a
file is untrusted input.

A path in a look file resolves against the look's own folder (never the working folder), must stay
inside that folder or the extension's shipped textures unless the user allows outside files (an
add-on preference, off by default; ``--allow-outside-files`` on the command line), and must be an
image Pillow decodes, of sane dimensions. Shipped textures are named by their name, not a path.
Pure Python (Pillow), no Blender.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

from ..siblings import image_files, schema

LookError = schema.LookError
TEXTURE_DIR = image_files.TEXTURE_DIR
check_image = image_files.check_image


def image_fields(look: Any) -> Iterator[tuple[str, Any, str, Any]]:
    """(config key, settings object, field name, kind) of every image field of a look's levels."""
    for level in look.levels:
        for attr, _kind in schema.kinds(type(level)):
            table = getattr(level, attr)
            if not isinstance(table, schema.Settings):
                continue
            for name, kind in schema.kinds(type(table)):
                if isinstance(kind, schema.Texture):
                    yield f"levels.{level.name}.{attr}.{name}", table, name, kind


def is_path(value: str, kind: Any) -> bool:
    return value not in kind.options


def _inside(path: str, folder: str) -> bool:
    path, folder = os.path.realpath(path), os.path.realpath(folder)
    try:
        return os.path.commonpath([path, folder]) == folder
    except ValueError:  # other drive
        return False


def resolve(look: Any, base_dir: str, allow_outside: bool = False, source: str = "") -> list[str]:
    """Make a look's image paths absolute (relative ones and ``//`` against ``base_dir``, the look
    file's folder), in place; LookError for a path outside ``base_dir`` and the shipped textures
    (unless ``allow_outside``) and for a file that is not an image. Returns the outside paths used."""
    outside = []
    for key, table, name, kind in image_fields(look):
        value = getattr(table, name)
        if not is_path(value, kind):
            continue
        rel = value[2:] if value.startswith("//") else os.path.expanduser(value)
        path = os.path.normpath(os.path.join(base_dir, rel))
        if not (_inside(path, base_dir) or _inside(path, TEXTURE_DIR)):
            if not allow_outside:
                raise LookError(
                    f"{key}: the look asks for the image {path}, outside its own folder {base_dir}; "
                    "a look file may only use images beside it (allow outside files in the add-on "
                    "preferences, or pass --allow-outside-files, if you trust "
                    f"{os.path.basename(source) or 'this look'})"
                )
            outside.append(path)
        check_image(path, key, kind.square)
        setattr(table, name, path)
    return outside


def outside(look: Any, base_dir: str) -> list[str]:
    """The image paths of a look outside ``base_dir`` and the shipped textures."""
    return [
        getattr(t, n)
        for _k, t, n, kind in image_fields(look)
        if is_path(getattr(t, n), kind)
        and not (_inside(getattr(t, n), base_dir) or _inside(getattr(t, n), TEXTURE_DIR))
    ]


def relative(look: Any, base_dir: str) -> None:
    """Image paths inside ``base_dir`` written relative to it (the look file travels with its images)."""
    for _key, table, name, kind in image_fields(look):
        value = getattr(table, name)
        if is_path(value, kind) and os.path.isabs(value) and _inside(value, base_dir):
            setattr(table, name, os.path.relpath(value, base_dir).replace(os.sep, "/"))


def names_only(look: Any) -> None:
    """Image paths reduced to their file names (what a shared PNG records without its folders)."""
    for _key, table, name, kind in image_fields(look):
        value = getattr(table, name)
        if is_path(value, kind):
            setattr(table, name, os.path.basename(value))
