# SPDX-License-Identifier: GPL-3.0-or-later
"""Centre-line strokes of a level's contour lines, for the line art's ``lines`` layer.

A level's line image (how much of each pixel its contour lines cover, rendered by ``line_art``) is
thresholded, thinned to a one-pixel skeleton (SimpleITK's ``BinaryThinning``), and the skeleton's
pixels are chained into long polylines (``shapely.line_merge`` through every pixel with two
neighbours; short spurs the thinning leaves at a line's side are pruned, and at a junction the two
branches that continue each other most straightly are joined). Each point is then moved onto the
line's ridge and given the line's width from the image itself: the line's profile across the
stroke (sampled along the normal) gives its centre (the centroid of its part above half its peak),
its width (the full width at half the peak) and its strength (the peak).
The skeleton chaining, the junction joining and the profile sampling are written here because no
bundled library does them (skimage is not bundled; shapely merges lines only where two meet).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
import SimpleITK as sitk

SPUR_PX = 3.0  # a branch with a free end shorter than this is a thinning artefact
MIN_LENGTH_PX = 3.0  # shorter strokes (specks of noise, not lines the raster shows) are dropped
SIMPLIFY_PX = 0.3  # Douglas-Peucker tolerance of the refined centre lines
PROFILE_PX = 4.0  # how far across the line its profile is sampled, each side
PROFILE_STEP = 0.25


@dataclass
class Stroke:
    """One centre line: points (n, 2) in pixels (x right, y down, pixel centres at .5), each point's
    line width in pixels, whether it is closed (its last point joins its first) and its strength (the
    line image's typical peak along it, over the image's strongest lines': 1 where the raster draws it as
    strongly as its strongest)."""

    points: np.ndarray
    widths: np.ndarray
    closed: bool = False
    strength: float = 1.0

    @property
    def length(self) -> float:
        pts = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())

    @property
    def width(self) -> float:
        """The stroke's one width: the median of its points' widths."""
        return float(np.median(self.widths))


def skeleton(mask: np.ndarray) -> np.ndarray:
    """The one-pixel centre lines of a boolean mask (SimpleITK's binary thinning)."""
    img = sitk.GetImageFromArray(np.pad(mask, 1).astype(np.uint8))
    return sitk.GetArrayFromImage(sitk.BinaryThinning(img))[1:-1, 1:-1].astype(bool)


def _segments(skel: np.ndarray) -> np.ndarray:
    """The skeleton's neighbour links as two-point segments ((n, 2, 2), pixel centres): 4-neighbours
    always, a diagonal only where neither pixel beside it is set (so a corner is one link, not a
    triangle that would make every corner a junction). Found with array shifts, all at once."""
    s = skel.astype(bool)
    links = []
    for (dr, dc), mask in (
        ((0, 1), s[:, :-1] & s[:, 1:]),
        ((1, 0), s[:-1, :] & s[1:, :]),
        ((1, 1), s[:-1, :-1] & s[1:, 1:] & ~s[1:, :-1] & ~s[:-1, 1:]),
        ((1, -1), s[:-1, 1:] & s[1:, :-1] & ~s[1:, 1:] & ~s[:-1, :-1]),
    ):
        r, c = np.nonzero(mask)
        c = c + (1 if dc < 0 else 0)  # the down-left links start one column right of their mask's
        links.append(np.stack([c + 0.5, r + 0.5, c + dc + 0.5, r + dr + 0.5], axis=1))
    return np.concatenate(links).reshape(-1, 2, 2)


def _ends(lines: list) -> dict:
    """endpoint (x, y) -> [(line index, 0 for its start or -1 for its end)] of open lines."""
    ends: dict = {}
    for i, ln in enumerate(lines):
        if ln.is_ring:
            continue
        for k in (0, -1):
            ends.setdefault(tuple(np.round(ln.coords[k], 3)), []).append((i, k))
    return ends


def _prune(lines: list) -> list:
    """Drop the short branches with a free end that meet other lines at a junction (thinning spurs)."""
    ends = _ends(lines)
    degree = {p: len(v) for p, v in ends.items()}
    keep = []
    for ln in lines:
        if not ln.is_ring and ln.length < SPUR_PX:
            a, b = (tuple(np.round(ln.coords[k], 3)) for k in (0, -1))
            if min(degree[a], degree[b]) == 1 and max(degree[a], degree[b]) >= 3:
                continue
        keep.append(ln)
    return keep


def _direction(ln, k: int) -> np.ndarray:
    """Unit direction pointing out of line ``ln`` at its end ``k`` (0 start, -1 end), over ~4 px."""
    pts = np.asarray(ln.coords)
    if k == 0:
        pts = pts[::-1]
    tip, back = pts[-1], pts[max(0, len(pts) - 5)]
    d = tip - back
    return d / max(np.linalg.norm(d), 1e-9)


def _join_junctions(lines: list) -> list:
    """At each junction (three or more line ends at one point) join the two branches that continue
    each other most straightly (their outward directions most opposed) into one line; the joined
    branches are then walked into chains (each line end joins at most one other)."""
    partner: dict = {}  # (line, end) -> (line, end) it continues into
    for members in _ends(lines).values():
        if len(members) < 3:
            continue
        pairs = [(a, b) for i, a in enumerate(members) for b in members[i + 1 :] if a[0] != b[0]]
        if not pairs:
            continue
        a, b = min(
            pairs,
            key=lambda ab: float(np.dot(_direction(lines[ab[0][0]], ab[0][1]), _direction(lines[ab[1][0]], ab[1][1]))),
        )
        partner[a], partner[b] = b, a
    if not partner:
        return lines
    out, done = [], set()

    def walk(i, k):  # from line i's end k (its free side) along the joins; the chain's points
        pts = []
        while i not in done:
            done.add(i)
            c = np.asarray(lines[i].coords)
            c = c if k == 0 else c[::-1]  # now running away from end k
            pts.append(c if not pts else c[1:])
            nxt = partner.get((i, -1 if k == 0 else 0))
            if nxt is None:
                break
            i, k = nxt
        return np.vstack(pts)

    starts = [(i, k) for i in range(len(lines)) for k in (0, -1) if not lines[i].is_ring and (i, k) not in partner]
    for i, k in starts + [(i, 0) for i in range(len(lines))]:  # then the closed loops of joins
        if i not in done:
            pts = walk(i, k)
            closed = len(pts) > 3 and np.allclose(pts[0], pts[-1])
            out.append(shapely.LinearRing(pts[:-1]) if closed and len(pts) > 4 else shapely.LineString(pts))
    return out


def chains(skel: np.ndarray) -> list:
    """The skeleton's pixels chained into long shapely LineStrings (rings where a line closes)."""
    segs = _segments(skel)
    if not len(segs):
        return []
    # shapely's array functions make the segments' and lines' collections at once (not one by one)
    merged = shapely.line_merge(shapely.multilinestrings(shapely.linestrings(segs)))
    lines = list(getattr(merged, "geoms", [merged]))
    for _ in range(2):
        lines = _prune(lines)
        merged = shapely.line_merge(shapely.multilinestrings(lines))
        lines = list(getattr(merged, "geoms", [merged]))
    return [ln for ln in _join_junctions(lines) if ln.length >= MIN_LENGTH_PX]


def _bilinear(z: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """An image sampled at pixel coordinates (x, y) (pixel centres at .5), from ``z``: the image padded
    with a pixel of 0 each side (0 outside)."""
    fx, fy = x - 0.5 + 1.0, y - 0.5 + 1.0
    x0 = np.clip(np.floor(fx).astype(int), 0, z.shape[1] - 2)
    y0 = np.clip(np.floor(fy).astype(int), 0, z.shape[0] - 2)
    tx, ty = np.clip(fx - x0, 0, 1), np.clip(fy - y0, 0, 1)
    top = z[y0, x0] * (1 - tx) + z[y0, x0 + 1] * tx
    bottom = z[y0 + 1, x0] * (1 - tx) + z[y0 + 1, x0 + 1] * tx
    return top * (1 - ty) + bottom * ty


def refine(padded: np.ndarray, pts: np.ndarray, closed: bool, threshold: float) -> tuple:
    """(points on the line's ridge, widths, strengths): the line's profile across each point (the run
    of samples above half the threshold that holds the point: not a neighbouring line) gives its width
    (its full width at half its peak) and its strength (the peak: how strongly the raster draws it);
    the point moves along its normal to the centroid of the profile's part above half the peak."""
    if closed:
        tangent = np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)
    else:
        tangent = np.gradient(pts, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    t = np.arange(-PROFILE_PX, PROFILE_PX + 1e-9, PROFILE_STEP)
    prof = _bilinear(padded, pts[:, :1] + normal[:, :1] * t[None], pts[:, 1:] + normal[:, 1:] * t[None])
    mid = len(t) // 2

    def through_mid(above):  # the contiguous run of True samples through the point
        run = np.zeros_like(above)
        run[:, mid:] = np.cumprod(above[:, mid:], axis=1)
        run[:, : mid + 1] |= np.cumprod(above[:, : mid + 1][:, ::-1], axis=1)[:, ::-1].astype(bool)
        return run

    v = np.where(through_mid(prof >= 0.5 * threshold), prof, 0.0)
    peak = v.max(axis=1)
    core = np.where(v >= 0.5 * peak[:, None], v, 0.0) * (peak[:, None] > 0)
    total = core.sum(axis=1)
    ok = total > 0
    shift = np.where(ok, (core * t[None]).sum(axis=1) / np.maximum(total, 1e-9), 0.0)
    widths = np.where(ok, (core > 0).sum(axis=1) * PROFILE_STEP, 1.0)
    return pts + normal * shift[:, None], np.clip(widths, 0.5, 2 * PROFILE_PX), np.clip(peak, 0.0, 1.0)


def centre_lines(img: np.ndarray, threshold: float) -> list:
    """The strokes of line image ``img`` ((h, w), top row first) where it is at least ``threshold``."""
    if threshold <= 0.0:
        return []
    mask = img >= threshold
    if mask.sum() < MIN_LENGTH_PX:
        return []
    out = []
    padded = np.pad(img.astype(np.float64), 1)
    typical = float(np.percentile(img[mask], 95))  # the level's strongest lines: strength 1
    for ln in chains(skeleton(mask)):
        closed = bool(ln.is_ring)
        pts = np.asarray(ln.coords)[:-1] if closed else np.asarray(ln.coords)
        if len(pts) < 2:
            continue
        pts, widths, strengths = refine(padded, pts, closed, threshold)
        line = shapely.LinearRing(pts) if closed and len(pts) >= 3 else shapely.LineString(pts)
        kept = np.asarray(line.simplify(SIMPLIFY_PX).coords)
        index = {tuple(p): i for i, p in enumerate(pts)}
        keep = [index[tuple(p)] for p in (kept[:-1] if closed else kept) if tuple(p) in index]
        if len(keep) < 2:
            continue
        strength = min(1.0, float(np.median(strengths)) / max(typical, 1e-6))
        out.append(Stroke(pts[keep], widths[keep], closed and len(keep) >= 3, strength))
    return out
