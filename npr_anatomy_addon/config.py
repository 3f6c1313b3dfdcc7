# SPDX-License-Identifier: GPL-3.0-or-later
"""Illustration config files (TOML): one scan, its import settings and a look.

TOML because it is readable and commented by hand, Python 3.11 reads it without extra packages
(``tomllib``), and its tables map one-to-one onto the dataclasses of ``look.py``. Nothing in a config
is ever executed. Unknown keys are errors naming the key; relative paths resolve against the
config file's folder.

    [scan]
    path = "../npr_anatomy_addon/data/samples/ct_head/CThead.mha"
    [scan.import]            # ImportSettings
    orientation = "LPI"
    [look]                   # Look: transfer_function, levels, level_blend, lighting, render
    [[look.levels]]
    name = "bone"
    ...
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass, field

from .look import (ImportSettings, Look, LookError, _color, _from_dict, check_fields, choice, flag, integer, num,
                   validate_parts)

FORMAT_VERSION = 1
VIEWS = ("ANTERIOR", "POSTERIOR", "LEFT", "RIGHT", "SUPERIOR", "INFERIOR")


@dataclass
class Camera:
    """A view preset, then an orbit around the scan (degrees) and a zoom (2 = twice as close)."""

    view: str = choice("ANTERIOR", VIEWS)
    azimuth: float = num(0.0, -360.0, 360.0)      # about the body axis, positive towards the patient's left
    elevation: float = num(0.0, -89.0, 89.0)      # up (towards superior)
    zoom: float = num(1.0, 0.1, 20.0)

    def validate(self):
        return check_fields(self)


@dataclass
class Output:
    """Image size, print resolution and background ("TRANSPARENT" or an (r, g, b) colour), and the
    extra outputs: ``exr`` = also a multilayer EXR (beauty, focus, context, depth) beside the PNG;
    ``turntable`` = that many frames orbiting the scan (numbered PNGs) instead of one image, with an
    animated GIF preview when ``preview`` is on."""

    size: list = field(default_factory=lambda: [1024, 1024])
    dpi: float = num(300.0, 1.0, 10000.0)
    background: object = "TRANSPARENT"
    exr: bool = flag(False)
    turntable: int = integer(0, 0, 3600)
    preview: bool = flag(True)

    def validate(self):
        check_fields(self)
        if (not isinstance(self.size, (list, tuple)) or len(self.size) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) and 8 <= v <= 16384 for v in self.size)):
            raise LookError(f"size: expected [width, height] in pixels (8 to 16384), got {self.size!r}")
        self.size = list(self.size)
        if self.background != "TRANSPARENT":
            self.background = _color("background", self.background)
        return self


@dataclass
class Illustration:
    scan: str = ""                                   # absolute path after loading
    import_settings: ImportSettings = field(default_factory=ImportSettings)
    look: Look = field(default_factory=Look)
    camera: Camera = field(default_factory=Camera)
    output: Output = field(default_factory=Output)

    def validate(self, need_scan: bool = True):
        if not isinstance(self.scan, str) or (need_scan and not self.scan):
            raise LookError("scan.path: missing: name the scan file or DICOM folder to render")
        self.import_settings.validate()
        self.look.validate()
        return validate_parts(self, {"camera": Camera, "output": Output})


def load(path, need_scan: bool = True) -> Illustration:
    """Read and validate a config file; raises LookError naming the file, the key and the bad value.

    ``need_scan=False`` accepts a file without ``[scan]`` (a look to apply to a scan already loaded)."""
    path = os.path.abspath(os.fspath(path))
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise LookError(f"{path}: config file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise LookError(f"{path}: not valid TOML: {exc}") from None
    try:
        return from_dict(data, os.path.dirname(path), need_scan)
    except LookError as exc:
        raise LookError(f"{path}: {exc}") from None


def from_dict(data: dict, base_dir: str, need_scan: bool = True) -> Illustration:
    known = {"format", "scan", "look", "camera", "output"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise LookError(f"unknown key(s) {', '.join(map(repr, unknown))}; known keys: {', '.join(sorted(known))}")
    if data.get("format", FORMAT_VERSION) != FORMAT_VERSION:
        raise LookError(f"format: {data['format']!r} is not supported (this version reads {FORMAT_VERSION})")
    scan = data.get("scan", {})
    if not isinstance(scan, dict):
        raise LookError("scan: expected a table with 'path'")
    bad = sorted(set(scan) - {"path", "import"})
    if bad:
        raise LookError(f"scan: unknown key(s) {', '.join(map(repr, bad))}; known keys: path, import")
    if need_scan and ("path" not in scan or not isinstance(scan["path"], str) or not scan["path"]):
        raise LookError("scan.path: missing: name the scan file or DICOM folder to render")
    if not isinstance(scan.get("path", ""), str):
        raise LookError(f"scan.path: expected a path, got {scan['path']!r}")
    scan_path = os.path.normpath(os.path.join(base_dir, os.path.expanduser(scan["path"]))) if scan.get("path") else ""
    imp = ImportSettings.from_dict(scan.get("import", {}), "scan.import")
    look = Look.from_dict(data.get("look", {}), "look")
    camera = _from_dict(Camera, data.get("camera", {}), "camera")
    output = _from_dict(Output, data.get("output", {}), "output")
    return Illustration(scan_path, imp, look, camera, output).validate(need_scan)


def to_dict(ill: Illustration, base_dir: str | None = None) -> dict:
    scan = ill.scan
    if base_dir:
        try:
            scan = os.path.relpath(scan, base_dir)
        except ValueError:  # other drive
            pass
    return {"format": FORMAT_VERSION,
            "scan": {"path": scan.replace(os.sep, "/"), "import": ill.import_settings.to_dict()},
            "look": ill.look.to_dict(),
            "camera": dataclasses.asdict(ill.camera),
            "output": {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(ill.output).items()}}


def save(ill: Illustration, path) -> str:
    """Write a config file (paths relative to its folder); the file appears only when complete."""
    path = os.path.abspath(os.fspath(path))
    text = dumps(to_dict(ill.validate(), os.path.dirname(path)))
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)
    return path


# --------------------------------------------------------------------------------------------
# A small TOML writer for these dicts (tomllib only reads)
# --------------------------------------------------------------------------------------------

def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"cannot write {v!r} to TOML")
        return repr(round(v, 6))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _is_table(v):
    return isinstance(v, dict)


def _is_table_array(v):
    return isinstance(v, (list, tuple)) and v and all(isinstance(x, dict) for x in v)


def dumps(data: dict, prefix: str = "") -> str:
    lines = []
    scalars = {k: v for k, v in data.items() if not _is_table(v) and not _is_table_array(v)}
    for k, v in scalars.items():
        lines.append(f"{k} = {_value(v)}")
    for k, v in data.items():
        name = f"{prefix}.{k}" if prefix else k
        if _is_table(v):
            body = dumps(v, name)
            lines.append(f"\n[{name}]" + ("\n" + body if body.strip() and not body.startswith("\n") else body))
        elif _is_table_array(v):
            for item in v:
                body = dumps(item, name)
                lines.append(f"\n[[{name}]]" + ("\n" + body if body.strip() and not body.startswith("\n") else body))
    return "\n".join(lines).lstrip("\n") + ("\n" if not prefix else "")

