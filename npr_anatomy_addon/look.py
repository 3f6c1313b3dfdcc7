# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed description of an illustration.

Plain dataclasses, no Blender: the importer, the material builders, the scripts and the tests all
speak these types, and every one of them round-trips through ``to_dict`` / ``from_dict`` (the form
config files use). Unknown keys and bad values raise :class:`LookError` naming the key.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from .errors import NprAnatomyError


class LookError(NprAnatomyError, ValueError):
    """A description (config file, dict) has a bad key or value."""


def _from_dict(cls, data, where: str):
    if not isinstance(data, dict):
        raise LookError(f"{where}: expected a table of settings, got {type(data).__name__}")
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise LookError(f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; "
                        f"known keys: {', '.join(names)}")
    obj = cls()
    for key, value in data.items():
        setattr(obj, key, value)
    try:
        obj.validate()
    except LookError as exc:
        raise LookError(f"{where}.{exc}") from None
    return obj


def _number(name, value, lo=-math.inf, hi=math.inf):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise LookError(f"{name}: expected a number, got {value!r}")
    if not lo <= value <= hi:
        raise LookError(f"{name}: {value!r} is out of range [{lo:g}, {hi:g}]")
    return float(value)


# --------------------------------------------------------------------------------------------
# Import
# --------------------------------------------------------------------------------------------

INTENSITY_MODES = ("AUTO", "HU", "PERCENTILE")


@dataclass
class ImportSettings:
    """How a scan becomes a normalised volume.

    Density rule (``intensity``):
    - ``HU``: CT in Hounsfield units; density = (HU - hu_low) / (hu_high - hu_low), clipped to [0, 1].
      The default window -1024..1700 HU puts air at 0, water/soft tissue near 0.38-0.40 and dense bone
      at 1.0.
    - ``PERCENTILE``: uncalibrated data (scanner numbers, MRI); the percentiles ``percentile_low`` and
      ``percentile_high`` of all voxel values map to 0 and 1.
    - ``AUTO``: HU when the file says CT (DICOM) or its air sits near -1000, otherwise PERCENTILE.
    """

    scale: float = 0.001              # Blender units per millimetre (real size: 1 mm = 0.001 m)
    intensity: str = "AUTO"
    hu_low: float = -1024.0
    hu_high: float = 1700.0
    percentile_low: float = 0.5
    percentile_high: float = 99.9
    air_threshold: float = 0.1        # density below this (after a 1-voxel dilation) is inactive air
    smoothing: float = 1.0            # Gaussian sigma of the gradient, in voxels (of the finest axis)
    orientation: str = ""             # "" = from the file; else e.g. "LPI" (see scan_io.read_scan)
    keep_origin: bool = False         # False: centre the scan on the world origin
    series_id: str = ""               # DICOM series; "" = the largest in the folder

    def validate(self):
        _number("scale", self.scale, 1e-6, 1e3)
        if self.scale <= 0:
            raise LookError("scale: must be > 0")
        if self.intensity not in INTENSITY_MODES:
            raise LookError(f"intensity: {self.intensity!r} is not one of {', '.join(INTENSITY_MODES)}")
        _number("hu_low", self.hu_low, -5000, 5000)
        _number("hu_high", self.hu_high, -5000, 5000)
        if self.hu_high <= self.hu_low:
            raise LookError(f"hu_high: {self.hu_high!r} must be above hu_low ({self.hu_low!r})")
        _number("percentile_low", self.percentile_low, 0, 100)
        _number("percentile_high", self.percentile_high, 0, 100)
        if self.percentile_high <= self.percentile_low:
            raise LookError(f"percentile_high: {self.percentile_high!r} must be above percentile_low")
        _number("air_threshold", self.air_threshold, 0.0, 0.9)
        _number("smoothing", self.smoothing, 0.3, 5.0)
        if not isinstance(self.orientation, str):
            raise LookError(f"orientation: expected a string such as 'LPS', got {self.orientation!r}")
        if self.orientation:
            from .scan_io import orientation_direction
            try:
                orientation_direction(self.orientation)
            except ValueError as exc:
                raise LookError(f"orientation: {exc}") from None
        if not isinstance(self.keep_origin, bool):
            raise LookError(f"keep_origin: expected true or false, got {self.keep_origin!r}")
        if not isinstance(self.series_id, str):
            raise LookError(f"series_id: expected a string, got {self.series_id!r}")
        return self

    def cache_fields(self) -> dict:
        """The settings that change the grids (scale and placement only change the transform)."""
        return dataclasses.asdict(self)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data, where="import"):
        return _from_dict(cls, data, where)


# --------------------------------------------------------------------------------------------
# Transfer function
# --------------------------------------------------------------------------------------------

@dataclass
class TFPoint:
    density: float = 0.0
    color: tuple = (1.0, 1.0, 1.0)
    opacity: float = 0.0

    def validate(self, name=""):
        p = f"{name}." if name else ""
        _number(f"{p}density", self.density, 0.0, 1.0)
        if (not isinstance(self.color, (list, tuple)) or len(self.color) != 3):
            raise LookError(f"{p}color: expected 3 components (r, g, b), got {self.color!r}")
        for c in self.color:
            _number(f"{p}color", c, 0.0, 1.0)
        self.color = tuple(float(c) for c in self.color)
        _number(f"{p}opacity", self.opacity, 0.0, 1.0)
        return self


@dataclass
class Peak:
    """One tissue peak of the transfer function: a trapezoid in density with a colour."""

    center: float = 0.4
    width: float = 0.06
    opacity: float = 0.5
    color: tuple = (1.0, 1.0, 1.0)

    def validate(self, name=""):
        p = f"{name}." if name else ""
        _number(f"{p}center", self.center, 0.0, 1.0)
        _number(f"{p}width", self.width, 0.0, 1.0)
        self.color = TFPoint(self.center, self.color, self.opacity).validate(name).color
        return self


@dataclass
class TransferFunction:
    """Density -> (colour, opacity).

    Opacity is per unit length: ``opacity_scale`` is the extinction (1/mm) of a sample of opacity 1,
    so the look does not depend on the voxel size, the step size or the Blender scale.
    The three peaks (skin, bone, other) are the panel's sliders; ``extra_points`` add any further
    control points (density, colour, opacity) on top of them.
    """

    # Defaults, in the density of ImportSettings (air 0, soft tissue ~0.38-0.41, bone from ~0.48):
    # skin = the air/soft-tissue transition (a thin shell, so the soft tissue inside stays clear and
    # the skull shows through), bone = cancellous to cortical bone, other = the densest values
    # (teeth enamel, fillings, contrast agent).
    skin: Peak = field(default_factory=lambda: Peak(0.30, 0.10, 0.05, (0.90, 0.60, 0.50)))
    bone: Peak = field(default_factory=lambda: Peak(0.74, 0.46, 0.90, (0.96, 0.93, 0.84)))
    other: Peak = field(default_factory=lambda: Peak(0.985, 0.015, 1.0, (1.0, 1.0, 0.97)))
    extra_points: list = field(default_factory=list)
    opacity_scale: float = 2.0        # extinction per mm at opacity 1

    def validate(self):
        for name in ("skin", "bone", "other"):
            peak = getattr(self, name)
            if isinstance(peak, dict):
                peak = _from_dict_peak(peak, name)
                setattr(self, name, peak)
            peak.validate(name)
        pts = []
        for i, p in enumerate(self.extra_points):
            if isinstance(p, dict):
                p = _from_dict_point(p, f"extra_points[{i}]")
            p.validate(f"extra_points[{i}]")
            pts.append(p)
        self.extra_points = pts
        _number("opacity_scale", self.opacity_scale, 0.0, 1e4)
        return self

    def points(self) -> list[TFPoint]:
        """Control points, sorted by density, piecewise-linear in between (what the shader evaluates)."""
        pts: list[TFPoint] = [TFPoint(0.0, (0.0, 0.0, 0.0), 0.0)]
        for peak in (self.skin, self.bone, self.other):
            half = peak.width / 2.0
            ramp = max(0.01, min(0.04, half))
            lo, hi = peak.center - half, peak.center + half
            pts += [TFPoint(max(0.0, lo - ramp), peak.color, 0.0),
                    TFPoint(max(0.0, lo), peak.color, peak.opacity),
                    TFPoint(min(1.0, hi), peak.color, peak.opacity)]
            if hi + ramp < 1.0:
                pts.append(TFPoint(hi + ramp, peak.color, 0.0))
        pts += list(self.extra_points)
        pts.sort(key=lambda p: p.density)
        return pts

    def evaluate(self, density: float) -> tuple[tuple, float]:
        pts = self.points()
        if density <= pts[0].density:
            return tuple(pts[0].color), pts[0].opacity
        for a, b in zip(pts, pts[1:]):
            if a.density <= density <= b.density:
                t = 0.0 if b.density == a.density else (density - a.density) / (b.density - a.density)
                col = tuple(ca + (cb - ca) * t for ca, cb in zip(a.color, b.color))
                return col, a.opacity + (b.opacity - a.opacity) * t
        return tuple(pts[-1].color), pts[-1].opacity

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data, where="transfer_function"):
        return _from_dict(cls, data, where)


def _from_dict_peak(d, name):
    return _from_dict(Peak, d, name)


def _from_dict_point(d, name):
    return _from_dict(TFPoint, d, name)
