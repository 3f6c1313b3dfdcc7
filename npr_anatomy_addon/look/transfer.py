# SPDX-License-Identifier: GPL-3.0-or-later
"""The transfer function: density -> (colour, opacity), from three tissue peaks and extra points.

Settings classes for the config/panel, and the point algorithm as pure functions (no Blender).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..siblings import schema

Settings, num, colour, nested, items = schema.Settings, schema.num, schema.colour, schema.nested, schema.items

PEAKS = ("skin", "bone", "other")
AT_DOC = (
    "instead of a fixed density, on a tissue class or value of each scan: 'bone', 'soft tissue' (CT), "
    "'class 3 of 4', 'brightest', '300 HU', '120 units' or a density; empty: the density set here"
)


@dataclass
class TFPoint(Settings):
    density: float = num(0.0, 0.0, 1.0, "Where the point sits, in density (0..1)")
    color: tuple = colour((1.0, 1.0, 1.0), "Colour at this density")
    opacity: float = num(0.0, 0.0, 1.0, "Opacity at this density")
    at: str = schema.text(
        "",
        "Place the point at a value of each scan instead of a fixed density: '300 HU', "
        "'120 units' (the scan's own units; a point outside the scan's intensity window cuts the "
        "function there); empty: the density set here",
        label="At",
    )


@dataclass
class Peak(Settings):
    """One tissue peak of the transfer function: a trapezoid in density with a colour."""

    center: float = num(0.4, 0.0, 1.0, "Middle of the peak, in density (0..1)")
    width: float = num(0.06, 0.0, 1.0, "Width of the peak's flat top, in density")
    opacity: float = num(0.5, 0.0, 1.0, "Opacity of the tissue in this peak")
    color: tuple = colour((1.0, 1.0, 1.0), "Colour of the tissue in this peak")
    at: str = schema.text("", "Centre the peak, " + AT_DOC, label="Centre at")
    name: str = schema.text(
        "",
        "Your name for the tissue of this peak (brain, vessels, scalp...); empty: the peak's own (skin, bone, other)",
    )


@dataclass
class TransferFunction(Settings):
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
    skin: Peak = nested(Peak, lambda: Peak(0.30, 0.10, 0.05, (0.90, 0.60, 0.50)), "The skin peak")
    bone: Peak = nested(Peak, lambda: Peak(0.74, 0.46, 0.90, (0.96, 0.93, 0.84)), "The bone peak")
    other: Peak = nested(
        Peak, lambda: Peak(0.985, 0.015, 1.0, (1.0, 1.0, 0.97)), "The densest values: enamel, fillings, contrast agent"
    )
    extra_points: list = items(TFPoint, hi=16, doc="Further control points on top of the peaks")
    opacity_scale: float = num(
        2.0,
        0.0,
        1e4,
        "Extinction per millimetre of a sample of opacity 1 (independent of voxel size)",
        soft=(0.0, 20.0),
    )
    shift: float = num(
        0.0,
        -1.0,
        1.0,
        "Move the whole transfer function (every peak and point, and the level "
        "thresholds) along the density axis: adapts a look to a scan whose tissues sit higher "
        "or lower",
        soft=(-0.3, 0.3),
    )
    stretch: float = num(
        1.0,
        0.2,
        5.0,
        "Widen (above 1) or narrow (below 1) the whole transfer function about "
        "the middle of the density range (0.5): every peak's width and the distances between "
        "peaks, points and level thresholds",
        soft=(0.5, 2.0),
    )

    def peaks(self) -> tuple[Peak, ...]:
        return tuple(getattr(self, name) for name in PEAKS)

    def points(self) -> list[TFPoint]:
        return control_points(self.peaks(), self.extra_points)

    def evaluate(self, density: float) -> tuple[tuple, float]:
        return evaluate(self.points(), density)


def peak_corners(peak: Peak) -> list[tuple[float, float]]:
    """(density, opacity) corners of one peak's trapezoid; ramps of 0.01-0.04 on either side."""
    half = peak.width / 2.0
    ramp = max(0.01, min(0.04, half))
    lo, hi = peak.center - half, peak.center + half
    left = [(lo - ramp, 0.0), (lo, peak.opacity)] if lo - ramp > 0.0 else [(0.0, peak.opacity)]
    right = [(hi, peak.opacity), (hi + ramp, 0.0)] if hi + ramp < 1.0 else [(1.0, peak.opacity)]
    return left + right  # a peak that reaches either end stays opaque up to it


def _interp(x: float, xs, ys) -> float:
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if x0 <= x <= x1:
            return y0 if x1 == x0 else y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return 0.0


def _winner(peaks, corners):
    """opacity(i, d) of peak i, and best(d) = (index of the peak that wins at d, its opacity)."""

    def opacity(i, d):
        xs, ys = zip(*corners[i])
        return 0.0 if d < xs[0] or d > xs[-1] else float(_interp(d, xs, ys))

    def best(d):
        vals = [opacity(i, d) for i in range(len(peaks))]
        top = max(vals)
        if top <= 0.0:  # between peaks: the nearest one's colour
            return min(range(len(peaks)), key=lambda i: abs(peaks[i].center - d)), 0.0
        return vals.index(top), top

    return opacity, best


def _with_crossings(xs, opacity, best) -> list[float]:
    """``xs`` plus, where the winning peak changes between two corners, the crossing of their slopes."""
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
    return full


def _drop_collinear(pts: list[TFPoint]) -> list[TFPoint]:
    """Points that lie on the straight line through their neighbours go (a ColorRamp holds 32)."""
    keep = [pts[0]]
    for p, q in zip(pts[1:-1], pts[2:]):
        r = keep[-1]
        t = (p.density - r.density) / (q.density - r.density) if q.density > r.density else 0.0
        same = r.color == p.color == q.color
        if not (same and abs(r.opacity + (q.opacity - r.opacity) * t - p.opacity) < 1e-9):
            keep.append(p)
    keep.append(pts[-1])
    return keep


# The density ``stretch`` scales about: fixed (the middle of the density range), so that editing a peak
# never moves the others (a pivot taken from the peaks would follow every drag).
STRETCH_PIVOT = 0.5


def moved(tf: TransferFunction, density: float, about: float) -> float:
    """Where ``shift`` and ``stretch`` put a density (clipped to 0..1)."""
    return min(1.0, max(0.0, about + (density - about) * tf.stretch + tf.shift))


def placed_points(points: list, where: Any) -> list:
    """``points`` with each point that has ``at`` put at ``where(at)`` (a density, perhaps outside 0..1), the
    piecewise-linear function they make then cut to densities 0..1 (a point is added where a segment crosses 0
    or 1, so there are never more points than before), sorted; the points are plain densities now (``at``
    cleared). Beyond its end points the function is constant, as ``evaluate`` is."""
    raw = sorted(((where(p.at) if p.at else p.density, tuple(p.color), p.opacity) for p in points), key=lambda q: q[0])

    def cut(a, b, x):
        t = (x - a[0]) / (b[0] - a[0])
        return (x, tuple(u + t * (v - u) for u, v in zip(a[1], b[1])), a[2] + t * (b[2] - a[2]))

    out = [q for q in raw if 0.0 <= q[0] <= 1.0]
    for a, b in zip(raw, raw[1:]):
        for x in (0.0, 1.0):
            if a[0] < x < b[0] and not any(q[0] == x for q in out):
                out.append(cut(a, b, x))
    if not out:  # the whole function beyond one end of the window: its constant value there
        end = raw[0] if raw[0][0] > 1.0 else raw[-1]
        out = [(0.0, end[1], end[2])]
    out.sort(key=lambda q: q[0])
    return [TFPoint(d, c, o) for d, c, o in out]


def shift_and_stretch(tf: TransferFunction, levels: list) -> None:
    """Apply ``tf.shift`` and ``tf.stretch`` in place to the peaks, extra points and level thresholds
    (``levels``, the last one's 0 stays), then reset them to 0 and 1: what the material draws."""
    if tf.shift == 0.0 and tf.stretch == 1.0:
        return
    about = STRETCH_PIVOT
    for p in tf.peaks():
        p.center = moved(tf, p.center, about)
        p.width = min(1.0, p.width * tf.stretch)
    for pt in tf.extra_points:
        pt.density = moved(tf, pt.density, about)
    for lv in levels[:-1]:
        lv.min_density = moved(tf, lv.min_density, about)
    tf.shift, tf.stretch = 0.0, 1.0


_cache: dict = {}  # key of (peaks, extra points) -> control points: a drag recomputes them a few times


def control_points(peaks: tuple, extra_points: Any = ()) -> list[TFPoint]:
    """Control points, sorted by density, piecewise-linear in between (what the shader evaluates).

    Where peaks overlap the higher one wins (the opacity is the maximum of the trapezoids, with
    the colour of the peak that gives it), so raising one peak never carves a dip into another;
    ``extra_points`` are then added as given. With every peak at opacity 0 the extra points alone are
    the transfer function (a function given by points, e.g. a 3D Slicer preset). (Fresh TFPoint
    objects each call: callers may keep them.)
    """
    key = tuple((p.center, p.width, p.opacity, tuple(p.color)) for p in peaks) + tuple(
        (e.density, tuple(e.color), e.opacity) for e in extra_points
    )
    if key not in _cache:
        if len(_cache) > 256:
            _cache.clear()
        _cache[key] = [(p.density, tuple(p.color), p.opacity) for p in _control_points(peaks, extra_points)]
    return [TFPoint(d, c, o) for d, c, o in _cache[key]]


def _control_points(peaks: tuple, extra_points: Any = ()) -> list[TFPoint]:
    if extra_points and all(p.opacity == 0.0 for p in peaks):  # every peak off: the points alone
        return sorted(extra_points, key=lambda p: p.density)
    corners = [peak_corners(p) for p in peaks]
    opacity, best = _winner(peaks, corners)
    xs = sorted({min(1.0, max(0.0, x)) for c in corners for x, _ in c} | {0.0, 1.0})
    pts: list[TFPoint] = []
    for d in _with_crossings(xs, opacity, best):
        i, op = best(d)
        pts.append(TFPoint(d, peaks[i].color if d > 0.0 else (0.0, 0.0, 0.0), op))
    pts[0] = TFPoint(0.0, (0.0, 0.0, 0.0), 0.0) if pts[0].opacity == 0.0 else pts[0]
    keep = _drop_collinear(pts) + list(extra_points)
    keep.sort(key=lambda p: p.density)
    return keep


def evaluate(pts: list[TFPoint], density: float) -> tuple[tuple, float]:
    """(colour, opacity) at ``density`` of piecewise-linear control points."""
    if density <= pts[0].density:
        return tuple(pts[0].color), pts[0].opacity
    for a, b in zip(pts, pts[1:]):
        if a.density <= density <= b.density:
            t = 0.0 if b.density == a.density else (density - a.density) / (b.density - a.density)
            col = tuple(ca + (cb - ca) * t for ca, cb in zip(a.color, b.color))
            return col, a.opacity + (b.opacity - a.opacity) * t
    return tuple(pts[-1].color), pts[-1].opacity
