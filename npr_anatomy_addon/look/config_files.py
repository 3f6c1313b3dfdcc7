# SPDX-License-Identifier: GPL-3.0-or-later
"""Illustration config files (TOML): reading and writing only.

TOML because it is readable and commented by hand; Python 3.11 reads it (``tomllib``) and the
well-kept ``tomli-w`` writes it; its tables map one-to-one onto the settings classes
(``illustration.Illustration``). Nothing in a config is ever executed. Unknown keys are errors
naming the key; relative paths resolve against the config file's folder. A file holds only what
differs from the defaults (tables merge onto them, levels by name: ``schema.from_dict``); a look
file has no ``[scan]``:

    [look.transfer_function.skin]     # the default look, with a more opaque skin
    opacity = 0.15
    [[look.levels]]                    # and the bone level toon-shaded
    name = "bone"
    shading = "TOON"

An illustration adds ``[scan] path = "..."`` and, for that scan only, ``[scan.import]``.
"""

from __future__ import annotations

import copy
import math
import os
import re
import tomllib
from typing import Any

import tomli_w

from ..core.files import replaced_atomically
from ..io.import_settings import ImportSettings
from ..siblings import schema
from . import image_refs
from .illustration import Camera, Illustration, Output
from .model import Look

LookError = schema.LookError
FORMAT_VERSION = 1
MAX_BYTES = 1 << 20  # a config is a few KiB; anything over 1 MiB is not one
_TOP = ("format", "scan", "look", "camera", "output")
HEADER = (
    "# NPR Anatomy illustration settings. Every table holds only what differs from the defaults;\n"
    "# levels are changed, added or dropped (enabled = false) by name. See docs/user/config-files.md.\n"
)


def load(path: str, need_scan: bool = True, allow_outside: bool = False) -> Illustration:
    """Read and validate a config file; raises LookError naming the file, the key and the bad value.

    ``need_scan=False`` accepts a file without ``[scan]`` (a look to apply to a scan already loaded).
    Image paths resolve against the file's folder and must stay in it (or the shipped textures)
    unless ``allow_outside`` (``image_refs``): a config file is untrusted input."""
    path = os.path.abspath(os.fspath(path))
    if os.path.isdir(path):
        raise LookError(f"{path}: is a folder, not a config file")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
        if len(raw) > MAX_BYTES:
            raise LookError(f"{path}: is over {MAX_BYTES // 1024} KiB: not a config file")
        data = tomllib.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise LookError(f"{path}: config file not found") from None
    except OSError as exc:
        raise LookError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise LookError(f"{path}: is not a text file (not UTF-8): not a config file") from None
    except tomllib.TOMLDecodeError as exc:
        raise LookError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise LookError(f"{path}: not valid for a config: tables or arrays nested thousands deep") from None
    try:
        ill = from_dict(data, os.path.dirname(path), need_scan)
        image_refs.resolve(ill.look, os.path.dirname(path), allow_outside, path)
        return ill
    except LookError as exc:
        raise LookError(f"{path}: {exc}") from None


def _scan_path(scan: dict, base_dir: str, need_scan: bool) -> str:
    if not isinstance(scan, dict):
        raise LookError("scan: expected a table with 'path'")
    bad = sorted(set(scan) - {"path", "import", "labels"})
    if bad:
        raise LookError(f"scan: unknown key(s) {', '.join(map(repr, bad))}; known keys: path, import, labels")
    if not isinstance(scan.get("labels", ""), str):
        raise LookError(f"scan.labels: expected a path (a label map file or a folder of masks), got {scan['labels']!r}")
    if need_scan and ("path" not in scan or not isinstance(scan["path"], str) or not scan["path"]):
        raise LookError(
            "scan.path: missing: a look file has no [scan]; name the scan to render with --scan PATH, "
            'or add [scan] path = "..." (a scan file or DICOM folder)'
        )
    if not isinstance(scan.get("path", ""), str):
        raise LookError(f"scan.path: expected a path, got {scan['path']!r}")
    return os.path.normpath(os.path.join(base_dir, os.path.expanduser(scan["path"]))) if scan.get("path") else ""


def from_dict(data: dict, base_dir: str, need_scan: bool = True) -> Illustration:
    unknown = sorted(set(data) - set(_TOP))
    if unknown:
        raise LookError(f"unknown key(s) {', '.join(map(repr, unknown))}; known keys: {', '.join(sorted(_TOP))}")
    if data.get("format", FORMAT_VERSION) != FORMAT_VERSION:
        raise LookError(f"format: {data['format']!r} is not supported (this version reads {FORMAT_VERSION})")
    scan = data.get("scan", {})
    scan_path = _scan_path(scan, base_dir, need_scan)
    # tables as read: the illustration validates (and converts) each of them, once
    labels = scan.get("labels", "") if isinstance(scan, dict) else ""
    ill = Illustration(
        scan_path,
        scan.get("import", {}),
        data.get("look", {}),
        data.get("camera", {}),
        data.get("output", {}),
        labels=os.path.normpath(os.path.join(base_dir, os.path.expanduser(labels))) if labels else "",
    )
    return ill.validate(need_scan)


def _plain(value: Any) -> Any:
    """The dict of a settings tree in TOML's types (tuples become arrays; floats rounded to 6 digits, no -0.0)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write {value!r} to TOML")
        return round(value, 6) + 0.0  # + 0.0: no negative zero (-0.0 + 0.0 is 0.0)
    return value


def to_dict(ill: Illustration, base_dir: str | None = None, full: bool = False) -> dict:
    """The config tables of ``ill``: only what differs from the defaults (``full``: every setting;
    default levels the look does not have are listed with ``enabled = false``). ``base_dir``: write
    the scan path relative to it. Without a scan there is no ``[scan]`` table (a look file)."""
    out: dict[str, Any] = {"format": FORMAT_VERSION}
    scan: dict[str, Any] = {}
    tables = {"look": (ill.look, Look), "camera": (ill.camera, Camera), "output": (ill.output, Output)}
    if ill.scan:
        out["scan"] = scan
        scan["path"] = _relative(ill.scan, base_dir)
        if ill.labels:
            scan["labels"] = _relative(ill.labels, base_dir)
        tables["import"] = (ill.import_settings, ImportSettings)
    for key, (value, cls) in tables.items():
        data = value.full_dict() if full else schema.difference(value.to_dict(), cls().to_dict(), cls)
        if data or (full and key != "import"):
            if key == "import":
                scan["import"] = data
            else:
                out[key] = data
    return _plain(out)


def _relative(path: str, base_dir: str | None) -> str:
    if base_dir:
        try:
            path = os.path.relpath(path, base_dir)
        except ValueError:  # other drive
            pass
    return path.replace(os.sep, "/")


# An array of scalars as tomli-w writes it: one element per line (4 spaces in, a comma after), "]" at the start of
# a line. Elements holding brackets or braces (a nested array, a string with them) are left as written.
_MULTILINE_ARRAY = re.compile(r"\[\n((?: {4}[^\n\[\]{}]*,\n)+)\]")


def dumps(data: dict) -> str:
    """TOML text of ``data``: the one place the project writes TOML (configs, look files, the PNG's record, the
    batch's content keys). tomli-w writes every array one element per line; a colour or a size reads better on one
    line, so flat arrays are joined (tomli-w has no option for it: a few lines here)."""
    return _MULTILINE_ARRAY.sub(
        lambda m: "[" + ", ".join(line[4:-1] for line in m.group(1).splitlines()) + "]", tomli_w.dumps(_plain(data))
    )


def save(ill: Illustration, path: str, full: bool = False) -> str:
    """Write a config file (paths relative to its folder): only what differs from the defaults
    unless ``full``. The file appears only when complete."""
    path = os.path.abspath(os.fspath(path))
    ill = copy.deepcopy(ill.validate(need_scan=False))
    image_refs.relative(ill.look, os.path.dirname(path))
    text = HEADER + dumps(to_dict(ill, os.path.dirname(path), full))
    with replaced_atomically(path, ".toml") as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path
