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


def validate_parts(obj, parts: dict):
    """Validate nested settings ``{attribute: class}`` of ``obj`` (dicts become instances), with the
    attribute's name in front of any error."""
    for key, cls in parts.items():
        part = getattr(obj, key)
        if isinstance(part, dict):
            part = _from_dict(cls, part, key)
        elif not isinstance(part, cls):
            raise LookError(f"{key}: expected a table of settings, got {part!r}")
        try:
            part.validate()
        except LookError as exc:
            raise LookError(f"{key}.{exc}") from None
        setattr(obj, key, part)
    return obj


def _number(name, value, lo=-math.inf, hi=math.inf):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise LookError(f"{name}: expected a number, got {value!r}")
    if not lo <= value <= hi:
        raise LookError(f"{name}: {value!r} is out of range [{lo:g}, {hi:g}]")
    return float(value)


def num(default, lo, hi):
    """A number field with its valid range (checked by ``check_fields``; the panel uses it too)."""
    return field(default=default, metadata={"range": (lo, hi)})


def integer(default, lo, hi):
    """A whole-number field with its valid range."""
    return field(default=default, metadata={"int_range": (lo, hi)})


def colour(default):
    return field(default=default, metadata={"colour": True})


def flag(default):
    return field(default=default, metadata={"flag": True})


def choice(default, options):
    return field(default=default, metadata={"choices": tuple(options)})


def vector(factory, size, lo, hi, count=None):
    """A list of up to ``size`` numbers in [lo, hi]. ``count`` = (name, min, max, shift): the panel
    keeps ``size`` values and an integer ``name`` (min..max); the list holds its first name+shift."""
    return field(default_factory=factory, metadata={"vector": (size, lo, hi), "count": count})


def text(default=""):
    """A free-text field (a name, a path)."""
    return field(default=default, metadata={"text": True})


def check_fields(obj):
    """Validate and normalise every field declared with num/colour/flag/choice; returns ``obj``."""
    for f in dataclasses.fields(obj):
        m, value = f.metadata, getattr(obj, f.name)
        if "range" in m:
            setattr(obj, f.name, _number(f.name, value, *m["range"]))
        elif "int_range" in m:
            lo, hi = m["int_range"]
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
                raise LookError(f"{f.name}: expected a whole number from {lo} to {hi}, got {value!r}")
        elif m.get("colour"):
            setattr(obj, f.name, _color(f.name, value))
        elif m.get("flag"):
            _flag(f.name, value)
        elif "choices" in m and value not in m["choices"]:
            raise LookError(f"{f.name}: {value!r} is not one of {', '.join(m['choices'])}")
    return obj


class Checked:
    """Settings whose every rule is in their field declarations."""

    def validate(self):
        return check_fields(self)


# --------------------------------------------------------------------------------------------
# Import
# --------------------------------------------------------------------------------------------

INTENSITY_MODES = ("AUTO", "HU", "PERCENTILE")
FILTERS_3D = ("NONE", "BOX", "BILATERAL", "KUWAHARA")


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

    scale: float = num(0.001, 1e-6, 1e3)        # Blender units per millimetre (real size: 1 mm = 0.001 m)
    intensity: str = choice("AUTO", INTENSITY_MODES)
    hu_low: float = num(-1024.0, -5000, 5000)
    hu_high: float = num(1700.0, -5000, 5000)
    percentile_low: float = num(0.5, 0, 100)
    percentile_high: float = num(99.9, 0, 100)
    air_threshold: float = num(0.1, 0.0, 0.9)   # density below this (after a 1-voxel dilation) is inactive air
    smoothing: float = num(1.0, 0.3, 5.0)       # Gaussian sigma of the gradient, in voxels (of the finest axis)
    orientation: str = ""             # "" = from the file; else e.g. "LPI" (see scan_io.read_scan)
    keep_origin: bool = flag(False)   # False: centre the scan on the world origin
    series_id: str = ""               # DICOM series; "" = the largest in the folder
    # 3D abstraction filter on the density, computed once: an extra grid ``density_filtered`` (and
    # ``normal_filtered`` from it when filter_normals) that each level can use (LevelStyle.filtered).
    # radius: box / Kuwahara half-size in voxels; bilateral: the spatial sigma in voxels.
    filter: str = choice("NONE", FILTERS_3D)
    filter_radius: float = num(2.0, 1.0, 6.0)
    filter_normals: bool = flag(True)

    def validate(self):
        check_fields(self)
        if self.hu_high <= self.hu_low:
            raise LookError(f"hu_high: {self.hu_high!r} must be above hu_low ({self.hu_low!r})")
        if self.percentile_high <= self.percentile_low:
            raise LookError(f"percentile_high: {self.percentile_high!r} must be above percentile_low")
        if not isinstance(self.orientation, str):
            raise LookError(f"orientation: expected a string such as 'LPS', got {self.orientation!r}")
        if self.orientation:
            from .scan_io import orientation_direction
            try:
                orientation_direction(self.orientation)
            except ValueError as exc:
                raise LookError(f"orientation: {exc}") from None
        if not isinstance(self.series_id, str):
            raise LookError(f"series_id: expected a string, got {self.series_id!r}")
        return self

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data, where="import"):
        return _from_dict(cls, data, where)


# --------------------------------------------------------------------------------------------
# Transfer function
# --------------------------------------------------------------------------------------------

def _check_named(obj, name):
    try:
        return check_fields(obj)
    except LookError as exc:
        raise LookError(f"{name}.{exc}" if name else str(exc)) from None


@dataclass
class TFPoint:
    density: float = num(0.0, 0.0, 1.0)
    color: tuple = colour((1.0, 1.0, 1.0))
    opacity: float = num(0.0, 0.0, 1.0)

    def validate(self, name=""):
        return _check_named(self, name)


@dataclass
class Peak:
    """One tissue peak of the transfer function: a trapezoid in density with a colour."""

    center: float = num(0.4, 0.0, 1.0)
    width: float = num(0.06, 0.0, 1.0)
    opacity: float = num(0.5, 0.0, 1.0)
    color: tuple = colour((1.0, 1.0, 1.0))

    def validate(self, name=""):
        return _check_named(self, name)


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
    opacity_scale: float = num(2.0, 0.0, 1e4)   # extinction per mm at opacity 1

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
        return check_fields(self)

    def peak_corners(self, peak: Peak) -> list[tuple[float, float]]:
        """(density, opacity) corners of one peak's trapezoid; ramps of 0.01-0.04 on either side."""
        half = peak.width / 2.0
        ramp = max(0.01, min(0.04, half))
        lo, hi = peak.center - half, peak.center + half
        left = [(lo - ramp, 0.0), (lo, peak.opacity)] if lo - ramp > 0.0 else [(0.0, peak.opacity)]
        right = [(hi, peak.opacity), (hi + ramp, 0.0)] if hi + ramp < 1.0 else [(1.0, peak.opacity)]
        return left + right   # a peak that reaches either end stays opaque up to it

    def points(self) -> list[TFPoint]:
        """Control points, sorted by density, piecewise-linear in between (what the shader evaluates).

        Where peaks overlap the higher one wins (the opacity is the maximum of the trapezoids, with
        the colour of the peak that gives it), so raising one peak never carves a dip into another;
        ``extra_points`` are then added as given.
        """
        peaks = (self.skin, self.bone, self.other)
        corners = [self.peak_corners(p) for p in peaks]

        def opacity(i, d):
            xs, ys = zip(*corners[i])
            return 0.0 if d < xs[0] or d > xs[-1] else float(_interp(d, xs, ys))

        def best(d):
            vals = [opacity(i, d) for i in range(len(peaks))]
            top = max(vals)
            if top <= 0.0:   # between peaks: the nearest one's colour
                return min(range(len(peaks)), key=lambda i: abs(peaks[i].center - d)), 0.0
            return vals.index(top), top

        xs = sorted({min(1.0, max(0.0, x)) for c in corners for x, _ in c} | {0.0, 1.0})
        # where the winning peak changes between two corners, add the crossing of their slopes
        full = []
        for a, b in zip(xs, xs[1:]):
            full.append(a)
            ia, ib = best(a)[0], best(b)[0]
            if ia != ib:
                fa = opacity(ia, a) - opacity(ib, a)
                fb = opacity(ia, b) - opacity(ib, b)
                if fa != fb:
                    t = fa / (fa - fb)
                    if 0.0 < t < 1.0:
                        full.append(a + (b - a) * t)
        full.append(xs[-1])
        pts: list[TFPoint] = []
        for d in full:
            i, op = best(d)
            pts.append(TFPoint(d, peaks[i].color if d > 0.0 else (0.0, 0.0, 0.0), op))
        pts[0] = TFPoint(0.0, (0.0, 0.0, 0.0), 0.0) if pts[0].opacity == 0.0 else pts[0]
        # drop points that lie on the straight line through their neighbours (ColorRamp holds 32)
        keep = [pts[0]]
        for p, q in zip(pts[1:-1], pts[2:]):
            r = keep[-1]
            t = (p.density - r.density) / (q.density - r.density) if q.density > r.density else 0.0
            same = r.color == p.color == q.color
            if not (same and abs(r.opacity + (q.opacity - r.opacity) * t - p.opacity) < 1e-9):
                keep.append(p)
        keep.append(pts[-1])
        keep += list(self.extra_points)
        keep.sort(key=lambda p: p.density)
        return keep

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


def _interp(x, xs, ys):
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if x0 <= x <= x1:
            return y0 if x1 == x0 else y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return 0.0


def _from_dict_peak(d, name):
    return _from_dict(Peak, d, name)


def _from_dict_point(d, name):
    return _from_dict(TFPoint, d, name)


# --------------------------------------------------------------------------------------------
# Styles (one stack per level)
# --------------------------------------------------------------------------------------------

SHADING_STYLES = ("NONE", "PHONG", "TOON", "TWO_TONE", "HATCHING", "XTOON")
XTOON_TEXTURES = ("warm_depth", "charcoal", "cool_warm", "banded")


def _color(name, value):
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise LookError(f"{name}: expected a colour of 3 components (r, g, b), got {value!r}")
    return tuple(_number(name, c, 0.0, 1.0) for c in value)


def _flag(name, value):
    if not isinstance(value, bool):
        raise LookError(f"{name}: expected true or false, got {value!r}")
    return value


def _thresholds(name, value, count=(1, 4)):
    if not isinstance(value, (list, tuple)) or not count[0] <= len(value) <= count[1]:
        raise LookError(f"{name}: expected {count[0]} to {count[1]} numbers, got {value!r}")
    vals = [_number(name, v, 0.0, 1.0) for v in value]
    return vals


@dataclass
class Contours(Checked):
    """Darken samples whose normal turns away from the viewer: |n.v| <= threshold."""

    enabled: bool = flag(True)
    threshold: float = num(0.3, 0.0, 1.0)
    color: tuple = colour((0.06, 0.04, 0.03))
    strength: float = num(0.9, 0.0, 1.0)
    gradient_gate: float = num(0.12, 0.0, 1.0)   # only where the normalised gradient magnitude exceeds this


@dataclass
class Phong(Checked):
    ambient: float = num(0.3, 0.0, 2.0)
    diffuse: float = num(0.75, 0.0, 2.0)
    specular: float = num(0.25, 0.0, 2.0)
    shininess: float = num(24.0, 1.0, 512.0)


@dataclass
class Toon:
    """Hard bands of n.l: a tone (multiplier of the tissue colour) per band.

    ``thresholds`` (1 to 4, ascending) split n.l into len+1 bands; ``tones`` holds one value per band.
    Default tones follow the dissertation: brighter bands change less.
    """

    thresholds: list = vector(lambda: [0.15, 0.35, 0.6, 0.85], 4, 0.0, 1.0, count=("bands", 2, 5, -1))
    tones: list = vector(lambda: [0.3, 0.55, 0.75, 0.9, 1.0], 5, 0.0, 2.0, count=("bands", 2, 5, 0))

    def validate(self):
        self.thresholds = _thresholds("thresholds", self.thresholds)
        if self.thresholds != sorted(self.thresholds):
            raise LookError(f"thresholds: must ascend, got {self.thresholds!r}")
        if not isinstance(self.tones, (list, tuple)) or len(self.tones) != len(self.thresholds) + 1:
            raise LookError(f"tones: expected {len(self.thresholds) + 1} values (one per band), got {self.tones!r}")
        self.tones = [_number("tones", t, 0.0, 2.0) for t in self.tones]
        return self


@dataclass
class TwoTone(Checked):
    """Gooch-style: mix(cool, warm, (1 + n.l) / 2) + specular, clamped to 1."""

    cool: tuple = colour((0.12, 0.25, 0.78))
    warm: tuple = colour((0.98, 0.62, 0.18))
    specular: float = num(0.25, 0.0, 2.0)
    shininess: float = num(24.0, 1.0, 512.0)


@dataclass
class Hatching:
    """Screen-space cross-hatching: stroke layer k is drawn where n.l < thresholds[k].

    Layers run at angle, angle + 90, angle + 45 and angle - 45 degrees; spacing is in image pixels.
    """

    spacing: float = num(6.0, 2.0, 200.0)
    angle: float = num(45.0, -360.0, 360.0)
    width: float = num(0.35, 0.05, 0.95)           # stroke width as a fraction of the spacing
    thresholds: list = vector(lambda: [0.6, 0.42, 0.26, 0.12], 4, 0.0, 1.0, count=("layers", 1, 4, 0))
    color: tuple = colour((0.08, 0.06, 0.05))
    strength: float = num(0.85, 0.0, 1.0)

    def validate(self):
        check_fields(self)
        self.thresholds = _thresholds("thresholds", self.thresholds)
        return self


@dataclass
class XToon:
    """2D tone texture looked up at (n.l, D); D = 1 - log(z/zmin)/log(zmax/zmin) from the depth z.

    ``texture``: one of the shipped textures (XTOON_TEXTURES) or a path to an image file.
    ``tint``: 0 = the texture's colours, 1 = multiplied by the tissue colour.
    """

    texture: str = field(default="warm_depth", metadata={"texture": XTOON_TEXTURES})
    tint: float = num(0.0, 0.0, 1.0)

    def validate(self):
        if not isinstance(self.texture, str) or not self.texture:
            raise LookError(f"texture: expected one of {', '.join(XTOON_TEXTURES)} or an image path, "
                            f"got {self.texture!r}")
        return check_fields(self)


@dataclass
class Abstraction(Checked):
    """Saturation variation: HSV saturation divided by ``saturation_factor``."""

    saturation: bool = flag(False)
    saturation_factor: float = num(2.0, 1.0, 100.0)


_STYLE_PARTS = {"contours": Contours, "phong": Phong, "toon": Toon, "two_tone": TwoTone,
                "hatching": Hatching, "xtoon": XToon, "abstraction": Abstraction}


@dataclass
class LevelStyle:
    """The complete style stack of one level: edges + one stylised shading + abstraction."""

    name: str = text("bone")
    min_density: float = num(0.46, 0.0, 1.0)   # the level holds samples from here up to the next level's min
    shading: str = choice("PHONG", SHADING_STYLES)
    filtered: bool = flag(False)               # use the import's 3D-filtered density and normals
    contours: Contours = field(default_factory=Contours)
    phong: Phong = field(default_factory=Phong)
    toon: Toon = field(default_factory=Toon)
    two_tone: TwoTone = field(default_factory=TwoTone)
    hatching: Hatching = field(default_factory=Hatching)
    xtoon: XToon = field(default_factory=XToon)
    abstraction: Abstraction = field(default_factory=Abstraction)

    def validate(self):
        if not isinstance(self.name, str) or not self.name:
            raise LookError(f"name: expected a non-empty string, got {self.name!r}")
        check_fields(self)
        return validate_parts(self, _STYLE_PARTS)

    def to_dict(self):
        return dataclasses.asdict(self)


LIGHT_MODES = ("HEADLIGHT", "OBJECT")


@dataclass
class Lighting:
    """HEADLIGHT: a light that follows the camera, from a direction offset up/left of the view axis
    (``headlight_offset`` = (right, up) in units of the view distance; (0, 0) = exactly from the camera).
    OBJECT: from the light object named ``light`` (sun: along its axis; others: from its position)."""

    mode: str = choice("HEADLIGHT", LIGHT_MODES)
    light: str = text("")
    headlight_offset: tuple = vector(lambda: (-0.35, 0.45), 2, -5.0, 5.0)

    def validate(self):
        if not isinstance(self.headlight_offset, (list, tuple)) or len(self.headlight_offset) != 2:
            raise LookError(f"headlight_offset: expected (right, up), got {self.headlight_offset!r}")
        self.headlight_offset = tuple(_number("headlight_offset", v, -5.0, 5.0) for v in self.headlight_offset)
        check_fields(self)
        if not isinstance(self.light, str):
            raise LookError(f"light: expected the name of a light object, got {self.light!r}")
        if self.mode == "OBJECT" and not self.light:
            raise LookError("light: mode OBJECT needs the name of a light object")
        return self


# --------------------------------------------------------------------------------------------
# Image-space (multi-pass) stage: a compositor stack after the render
# --------------------------------------------------------------------------------------------

POST_WHERE = ("ALL", "FOCUS", "CONTEXT")
ABSTRACTION_2D = ("NONE", "KUWAHARA", "ANISOTROPIC_KUWAHARA", "BILATERAL")
EDGES_2D = ("NONE", "SOBEL", "PREWITT", "DOG")
EDGE_SOURCES = ("IMAGE", "DEPTH", "NORMAL", "FOCUS_MASK")


@dataclass
class ImageAbstraction(Checked):
    """Kuwahara (classic / anisotropic, ``size`` px) or bilateral blur (``size`` px, colour
    ``threshold``) of the rendered image, where ``where`` says: ALL, FOCUS (the first level's
    pixels) or CONTEXT (the other levels')."""

    method: str = choice("NONE", ABSTRACTION_2D)
    size: float = num(6.0, 1.0, 50.0)
    threshold: float = num(0.1, 0.01, 1.0)
    where: str = choice("CONTEXT", POST_WHERE)


@dataclass
class ImageEdges(Checked):
    """Lines found in image space on ``source`` (the image, a depth image, a normal image, or the
    focus level's mask): Sobel / Prewitt gradient magnitude above ``threshold``, or a difference of
    Gaussians of widths ``width`` and ``width_ratio`` x ``width`` px; drawn in ``color`` where
    ``where`` says."""

    method: str = choice("NONE", EDGES_2D)
    source: str = choice("IMAGE", EDGE_SOURCES)
    width: float = num(1.0, 0.3, 10.0)
    width_ratio: float = num(1.6, 1.1, 5.0)
    threshold: float = num(0.1, 0.0, 1.0)
    color: tuple = colour((0.05, 0.03, 0.02))
    strength: float = num(1.0, 0.0, 1.0)
    where: str = choice("ALL", POST_WHERE)


@dataclass
class PostStack:
    """The optional image-space stage (off unless a method is chosen): abstraction, then edges."""

    abstraction: ImageAbstraction = field(default_factory=ImageAbstraction)
    edges: ImageEdges = field(default_factory=ImageEdges)

    def validate(self):
        return validate_parts(self, {"abstraction": ImageAbstraction, "edges": ImageEdges})

    @property
    def enabled(self) -> bool:
        return self.abstraction.method != "NONE" or self.edges.method != "NONE"

    def aux_modes(self) -> set:
        """The auxiliary images the stack needs: "FOCUS_MASK", "DEPTH", "NORMAL"."""
        need = set()
        if self.abstraction.method != "NONE" and self.abstraction.where != "ALL":
            need.add("FOCUS_MASK")
        if self.edges.method != "NONE":
            if self.edges.where != "ALL":
                need.add("FOCUS_MASK")
            if self.edges.source != "IMAGE":
                need.add(self.edges.source)
        return need


ENGINES = ("CYCLES", "EEVEE")
QUALITIES = ("DRAFT", "FINAL")


@dataclass
class RenderSettings(Checked):
    engine: str = choice("CYCLES", ENGINES)
    quality: str = choice("FINAL", QUALITIES)


def default_levels() -> list:
    """Focus + context: bone with Phong and contours; skin desaturated, unshaded, no contours."""
    # bone surfaces are clean: no gradient gate needed (and the gradient grid is then not read)
    bone = LevelStyle(name="bone", min_density=0.46, shading="PHONG", contours=Contours(gradient_gate=0.0))
    skin = LevelStyle(name="skin", min_density=0.0, shading="NONE",
                      contours=Contours(enabled=False), abstraction=Abstraction(saturation=True, saturation_factor=1.6))
    return [bone, skin]


@dataclass
class Look:
    """One illustration's look: transfer function, levels (focus first) and their styles, lighting, render.

    Levels are ordered from the densest down; level i holds samples with
    ``levels[i].min_density <= density < levels[i-1].min_density`` (smoothed over ``level_blend``),
    and the last level's ``min_density`` is 0. The default threshold 0.46 sits between soft tissue
    (0.38-0.41) and bone (from 0.48) in the import's density scale.
    """

    transfer_function: TransferFunction = field(default_factory=TransferFunction)
    levels: list = field(default_factory=default_levels)
    level_blend: float = num(0.02, 0.0, 0.2)
    lighting: Lighting = field(default_factory=Lighting)
    render: RenderSettings = field(default_factory=RenderSettings)
    post: PostStack = field(default_factory=PostStack)

    def validate(self):
        if isinstance(self.transfer_function, dict):
            self.transfer_function = _from_dict(TransferFunction, self.transfer_function, "transfer_function")
        self.transfer_function.validate()
        if not isinstance(self.levels, (list, tuple)) or not 1 <= len(self.levels) <= 8:
            raise LookError(f"levels: expected 1 to 8 levels, got {self.levels!r}")
        levels = []
        for i, lv in enumerate(self.levels):
            where = f"levels[{i}]"
            lv = _from_dict(LevelStyle, lv, where) if isinstance(lv, dict) else lv
            try:
                lv.validate()
            except LookError as exc:
                raise LookError(f"{where}.{exc}") from None
            levels.append(lv)
        mins = [lv.min_density for lv in levels]
        if mins != sorted(mins, reverse=True) or len(set(mins)) != len(mins):
            raise LookError(f"levels: min_density must strictly decrease from the first level, got {mins}")
        if mins[-1] != 0.0:
            raise LookError(f"levels[{len(levels) - 1}].min_density: the last level must start at 0, got {mins[-1]}")
        self.levels = levels
        _number("level_blend", self.level_blend, 0.0, 0.2)
        return validate_parts(self, {"lighting": Lighting, "render": RenderSettings, "post": PostStack})

    def level(self, name: str) -> LevelStyle:
        for lv in self.levels:
            if lv.name == name:
                return lv
        raise KeyError(name)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data, where="look"):
        return _from_dict(cls, data, where)

    def copy(self) -> "Look":
        return Look.from_dict(self.to_dict())
