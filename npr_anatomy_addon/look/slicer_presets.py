# SPDX-License-Identifier: GPL-3.0-or-later
"""3D Slicer volume-rendering presets (``presets.xml``) as looks. Pure (no Blender).

Slicer's presets file is an MRML scene of ``<VolumeProperty>`` elements, one per preset, each with its
functions as counted number lists in the data's units (Hounsfield for the CT presets):

- ``scalarOpacity="N v1 a1 v2 a2 ..."`` (N = the count of numbers that follow: 2 per point),
- ``colorTransfer="N v1 r1 g1 b1 ..."`` (4 per point),
- ``gradientOpacity`` (not carried over), ``shade``, ``ambient``, ``diffuse``, ``specular``,
  ``specularPower``.

A preset becomes a one-level look for its modality (from the name Slicer gives it: ``CT-`` CT, ``MR-``
MRI (``MR-T2-`` T2), ``US-``, ``uCT-``, ``DTI-`` OTHER; another name: CT when its points reach air in HU,
else any scan): its opacity and colour points merged on one axis (the union of both functions' positions,
each evaluated piecewise linearly there, as VTK does) become the transfer function's ``extra_points`` (the
three peaks off), each placed at its value in the scan's own units (``at = "300 HU"``, ``"120 units"``), as
Slicer places them; their ``density`` is where they fall in the import's default Hounsfield window (CT) or
across the preset's own range (the others), for a look not yet on a scan. VTK's opacity per unit distance
(1 mm) a becomes an extinction -ln(1 - a) per mm, so ``opacity_scale`` is the largest extinction and each
point's opacity its share of it; its colours, display values in VTK, become linear (``linear``). Shading on
gives a Phong level with the preset's terms, off an unshaded one. A preset with more merged points than a
transfer function holds (16) loses the points whose removal changes the functions least. ``notes`` says, in
one line per preset, what cannot mean the same on another
scan (raw intensities tuned on one scanner, a gradient opacity, Slicer's MIP and X-ray ray casting).

The file is untrusted input: at most 4 MiB, XML without entities or a DTD (``defusedxml`` is not
needed for that: such files are refused before parsing).
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

from ..core.errors import LookError
from ..io.import_settings import ImportSettings
from . import config_files as config
from .illustration import Illustration
from .model import Look

MAX_BYTES = 4 << 20
MAX_POINTS = 16
_A_MAX = 0.999999  # an opacity of 1 per mm would be an infinite extinction


@dataclass
class Preset:
    name: str
    opacity: list  # [(value, opacity per mm)]
    colour: list  # [(value, (r, g, b))]
    shade: bool = True
    ambient: float = 0.1
    diffuse: float = 0.9
    specular: float = 0.2
    specular_power: float = 10.0
    gradient: list = field(default_factory=list)  # [(gradient magnitude, opacity factor)]: not carried over


def _numbers(text: str, per: int, where: str) -> list:
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise LookError(f"{where}: not a list of numbers: {text[:60]!r}") from None
    if not values:
        return []
    count, rest = int(values[0]), values[1:]
    if count != len(rest) or count % per or not all(math.isfinite(v) for v in rest):
        raise LookError(f"{where}: says {count:g} numbers in groups of {per}, holds {len(rest)}")
    points = [tuple(rest[i : i + per]) for i in range(0, count, per)]
    xs = [p[0] for p in points]
    if xs != sorted(xs):
        raise LookError(f"{where}: the positions must not decrease")
    return points


def read_presets(path: str) -> list[Preset]:
    """The presets of a Slicer ``presets.xml`` (or any MRML file with ``VolumeProperty`` elements)."""
    path = os.path.abspath(os.fspath(path))
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise LookError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_BYTES:
        raise LookError(f"{path}: is over {MAX_BYTES >> 20} MiB: not a presets file")
    if re.search(rb"<!(DOCTYPE|ENTITY)", data):
        raise LookError(f"{path}: declares a DTD or entities: not read (a presets file has none)")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise LookError(f"{path}: is not XML ({exc})") from None
    presets = []
    for k, el in enumerate(root.iter("VolumeProperty")):
        name = el.get("name") or f"preset {k + 1}"
        where = f"{path}: {name}"
        opacity = [
            (v, min(max(a, 0.0), 1.0)) for v, a in _numbers(el.get("scalarOpacity", ""), 2, f"{where}: scalarOpacity")
        ]
        colour = [
            (v, tuple(min(max(c, 0.0), 1.0) for c in rgb))
            for v, *rgb in _numbers(el.get("colorTransfer", ""), 4, f"{where}: colorTransfer")
        ]
        if not opacity or not colour:
            raise LookError(f"{where}: needs scalarOpacity and colorTransfer points")

        def term(key: str, default: float) -> float:
            try:
                return float(el.get(key, default))
            except ValueError:
                raise LookError(f"{where}: {key}: not a number: {el.get(key)!r}") from None

        presets.append(
            Preset(
                name,
                opacity,
                colour,
                el.get("shade", "1") not in ("0", "false"),
                term("ambient", 0.1),
                term("diffuse", 0.9),
                term("specular", 0.2),
                term("specularPower", 10.0),
                _numbers(el.get("gradientOpacity", ""), 2, f"{where}: gradientOpacity"),
            )
        )
    if not presets:
        raise LookError(
            f"{path}: holds no VolumeProperty (a 3D Slicer volume-rendering presets file has one per preset)"
        )
    return presets


def _at(points: list, x: float) -> Any:
    """A piecewise-linear function of points [(x, y)] (y a number or a tuple) at x, constant beyond."""
    if x <= points[0][0]:
        return points[0][1]
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if x <= x1:
            t = 0.0 if x1 == x0 else (x - x0) / (x1 - x0)
            if isinstance(y0, tuple):
                return tuple(a + t * (b - a) for a, b in zip(y0, y1))
            return y0 + t * (y1 - y0)
    return points[-1][1]


def merged(preset: Preset, lo: float, hi: float) -> list:
    """[(value, (r, g, b), opacity per mm)] on the union of both functions' positions within [lo, hi]
    (and at lo and hi), refined where VTK's and the material's interpolations differ, simplified to
    MAX_POINTS. Hand-written: it is a few lines of interpolation and
    a greedy point removal; no well-kept library does exactly this for VTK-style functions."""
    xs = sorted({lo, hi} | {x for x, _ in preset.opacity + preset.colour if lo < x < hi})
    pts = [(x, _at(preset.colour, x), _at(preset.opacity, x)) for x in xs]

    def gap(i):  # VTK interpolates the opacity, the material the extinction: their difference mid-segment
        (x0, _, a0), (x1, _, a1) = pts[i], pts[i + 1]
        e0, e1 = (-math.log(1.0 - min(a, _A_MAX)) for a in (a0, a1))
        return abs(1.0 - math.exp(-(e0 + e1) / 2) - _at(preset.opacity, (x0 + x1) / 2))

    while len(pts) < MAX_POINTS:  # spare points go where the two interpolations differ most
        i = max(range(len(pts) - 1), key=gap)
        if gap(i) < 0.005:
            break
        x = (pts[i][0] + pts[i + 1][0]) / 2
        pts.insert(i + 1, (x, _at(preset.colour, x), _at(preset.opacity, x)))
    while len(pts) > MAX_POINTS:  # drop the inner point whose removal changes the functions least

        def cost(i):
            (x0, c0, a0), (x, c, a), (x1, c1, a1) = pts[i - 1], pts[i], pts[i + 1]
            t = (x - x0) / (x1 - x0) if x1 > x0 else 0.0
            return abs(a - (a0 + t * (a1 - a0))) + max(abs(v - (u + t * (w - u))) for u, v, w in zip(c0, c, c1))

        del pts[min(range(1, len(pts) - 1), key=cost)]
    return pts


def linear(v: float) -> float:
    """A display (sRGB) colour value as the scene-linear value a look holds. VTK draws a preset's colours as
    they are on the display, a look's colours are linear light (the render's Standard view encodes them as
    sRGB): without this a preset's tan skin would render pale. The sRGB curve (IEC 61966-2-1) is two lines;
    the pure modules have no colour-management library (Blender's is in bpy)."""
    return v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4


# Slicer's name prefixes: the kind of scan a preset is made for, and the unit its points are in.
_PREFIXES = (
    ("CT-", "CT"),
    ("MR-T2-", "MRI_T2"),
    ("MR-", "MRI"),
    ("US-", "OTHER"),
    ("uCT-", "OTHER"),
    ("DTI-", "OTHER"),
)


def modality(preset: Preset) -> str:
    """The look modality of a preset: from Slicer's name prefix; another name: CT when its points reach air in
    HU (-500 and below), else ANY."""
    for prefix, kind in _PREFIXES:
        if preset.name.startswith(prefix):
            return kind
    return "CT" if min(x for x, _ in preset.opacity + preset.colour) <= -500 else "ANY"


def notes(preset: Preset) -> str:
    """What of ``preset`` cannot mean the same on another scan, in one line ("" when it all carries over)."""
    out = []
    kind = modality(preset)
    if kind != "CT":
        out.append(
            f"its points are raw {'MRI ' if kind.startswith('MRI') else ''}intensities, tuned on the scans it "
            "was made for: on yours another scanner or sequence may put other tissue there (move them with "
            "the transfer function's shift and stretch)"
        )
    if any(abs(a - 1.0) > 1e-6 for _, a in preset.gradient):
        out.append("its gradient opacity is not carried over (uniform regions render more opaque than in Slicer)")
    if "MIP" in preset.name or "X-ray" in preset.name:
        out.append(
            "Slicer's maximum-intensity or X-ray ray casting is a view setting, not the preset's: here it is composited"
        )
    return f"{preset.name}: " + "; ".join(out) if out else ""


def to_look(preset: Preset, settings: ImportSettings | None = None) -> Look:
    """A one-level look of the preset for its modality, its points placed at the preset's values in the
    scan's units; ``density`` (before placing) in the Hounsfield window of ``settings`` (default: the
    import's) for CT, across the preset's own range for the others."""
    kind = modality(preset)
    if kind == "CT":
        s = settings or ImportSettings()
        lo, hi = s.hu_low, s.hu_high
    else:
        xs = [x for x, _ in preset.opacity + preset.colour]
        lo, hi = min(xs), max(max(xs), min(xs) + 1e-6)
    pts = merged(preset, lo, hi)
    ext = [max(0.0, -math.log(1.0 - min(a, _A_MAX))) for _, _, a in pts]  # per mm (max: no -0.0)
    scale = max(ext) or 1.0
    unit = "HU" if kind == "CT" else "units"
    points = [
        {
            "density": (x - lo) / (hi - lo),
            "color": [linear(v) for v in c],
            "opacity": e / scale,
            "at": f"{x:.6g} {unit}",
        }
        for (x, c, _), e in zip(pts, ext)
    ]
    off = {"opacity": 0.0}
    level = {
        "name": "tissue",
        "min_density": 0.0,
        "contours": {"enabled": False},
        "shading": "PHONG" if preset.shade else "NONE",
    }
    if preset.shade:
        level["phong"] = {
            "ambient": min(2.0, preset.ambient),
            "diffuse": min(2.0, preset.diffuse),
            "specular": min(2.0, preset.specular),
            "shininess": min(512.0, max(1.0, preset.specular_power)),
        }
    data = {
        "modality": kind,
        "transfer_function": {
            "skin": off,
            "bone": off,
            "other": off,
            "extra_points": points,
            "opacity_scale": min(1e4, scale),
        },
        "levels": [{"name": "bone", "enabled": False}, {"name": "skin", "enabled": False}, level],
    }
    return Look.from_dict(data)


def look_file_name(name: str) -> str:
    return (re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").lower() or "preset") + ".toml"


def convert(path: str, folder: str, note: Any = None) -> list[str]:
    """Write every preset of ``path`` as a look file in ``folder``; returns their paths. ``note(line)`` is
    given, in one line, what of a preset cannot mean the same on another scan (``notes``)."""
    os.makedirs(folder, exist_ok=True)
    out = []
    for preset in read_presets(path):
        target = os.path.join(folder, look_file_name(preset.name))
        config.save(Illustration("", ImportSettings(), to_look(preset)), target)
        out.append(target)
        line = notes(preset)
        if line and note:
            note(line)
    return out
