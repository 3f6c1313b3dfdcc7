# SPDX-License-Identifier: GPL-3.0-or-later
"""The user's own look library: a folder of look files (add-on preference *Look library*; default the
extension's user folder ``looks``), offered by *Save Look...*, listed in the presets menu after the
shipped looks, each with a thumbnail.

A thumbnail is rendered once per look (per version of its file: the name holds a hash of the file) on
the small bundled CT head, 96x96 DRAFT, by a separate process (``python -m npr_anatomy_addon render``
with the ``bpy`` module, or ``blender -b`` inside Blender), so the interface never waits for it; it is
cached in the library's ``.thumbnails`` folder and shown once it is there.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import bpy
import bpy.utils.previews

from ..io.samples import SAMPLES
from . import prefs

THUMB_SIZE = 96
_running: dict = {}  # thumbnail path -> Popen of the render making it
_icons = None  # previews collection of the thumbnails


def folder(context: bpy.types.Context | None = None) -> str:
    """The look library folder (created on first use)."""
    chosen = prefs.look_library(context)
    if chosen:
        path = os.path.abspath(bpy.path.abspath(chosen))
    else:
        try:
            path = bpy.utils.extension_path_user(prefs.ADDON_ID, path="looks", create=True)
        except (ValueError, AttributeError, KeyError):  # not installed as an extension (scripts, tests)
            path = os.path.join(os.path.expanduser("~"), ".config", "npr_anatomy", "looks")
    os.makedirs(path, exist_ok=True)
    return path


def user_looks(context: bpy.types.Context | None = None) -> list:
    base = folder(context)
    return sorted(os.path.join(base, n) for n in os.listdir(base) if n.lower().endswith(".toml"))


def thumbnail_path(look: str) -> str:
    with open(look, "rb") as fh:
        digest = hashlib.sha1(fh.read()).hexdigest()[:12]
    name = os.path.splitext(os.path.basename(look))[0]
    return os.path.join(os.path.dirname(look), ".thumbnails", f"{name}-{digest}.png")


def _command(look: str, out: str) -> list:
    args = [
        "render",
        look,
        "--scan",
        SAMPLES["CT_HEAD_SMALL"].path,
        "--modality",
        "CT",
        "--size",
        f"{THUMB_SIZE}x{THUMB_SIZE}",
        "--quality",
        "PREVIEW",
        "--output",
        out,
    ]
    if getattr(bpy.app, "module", False):
        return [sys.executable, "-m", "npr_anatomy_addon", *args]
    cli = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender_cli.py")
    return [bpy.app.binary_path, "-b", "--factory-startup", "-P", cli, "--", *args]


def ensure_thumbnail(look: str, wait: bool = False) -> str:
    """The thumbnail's path if it exists; otherwise start rendering it (``wait``: until done) and
    return "" (or the path, once waited for)."""
    try:
        out = thumbnail_path(look)
    except OSError:
        return ""
    if os.path.isfile(out):
        return out
    proc = _running.get(out)
    if proc is None:
        os.makedirs(os.path.dirname(out), exist_ok=True)
        env = dict(
            os.environ,
            PYTHONPATH=os.pathsep.join(
                [
                    os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                    os.environ.get("PYTHONPATH", ""),
                ]
            ),
        )
        proc = _running[out] = subprocess.Popen(
            _command(look, out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env
        )
    if wait:
        proc.wait()
    if proc.poll() is not None:
        _running.pop(out, None)
    return out if os.path.isfile(out) else ""


def icon(look: str) -> int:
    """The preview icon of a look's thumbnail (0 while it is being rendered)."""
    global _icons
    path = ensure_thumbnail(look)
    if not path:
        return 0
    if _icons is None:
        _icons = bpy.utils.previews.new()
    item = _icons.get(path) or _icons.load(path, path, "IMAGE")
    return item.icon_id


CLASSES: list = []


def unregister_extra() -> None:
    global _icons
    if _icons is not None:
        bpy.utils.previews.remove(_icons)
        _icons = None
    _running.clear()
