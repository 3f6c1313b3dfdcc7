# SPDX-License-Identifier: GPL-3.0-or-later
"""Edits made by dragging the transfer function's colour ramp, mapped back onto the look. Pure.

The panel shows the material's own colour ramp (Blender's ``template_color_ramp``): its elements are
the control points the look draws (``transfer.control_points`` of the placed, shifted peaks and the
extra points). When the user drags, recolours, adds or deletes an element, ``ramp_edit`` finds which
part of the look made that element and changes it there:

- an element of a peak: its colour is the peak's colour; on the peak's plateau its alpha is the peak's
  opacity and its position moves that edge of the plateau (centre and width follow); a foot of the
  ramp moves the whole peak; a peak placed on a class (``at``) becomes a plain density when dragged;
- an element of an extra point: that point's density, colour and opacity;
- a new element: a new extra point; a deleted element: its extra point goes, or its peak's opacity
  becomes 0.

Positions are undone through the shift and stretch (the ramp shows them applied). Elements where two
peaks cross are derived: editing them changes nothing, and the ramp snaps back.
"""

from __future__ import annotations

import copy
from typing import Any, Callable

from .model import Look
from .placement import placed
from .transfer import PEAKS, STRETCH_PIVOT, TFPoint, TransferFunction, control_points, peak_corners

EPS = 1e-5


def _tags(tf: TransferFunction, pts: list) -> list:
    """What made each control point: ("extra", j), ("peak", name, corner index, corners) or ("derived",)."""
    tags = []
    corners = {name: peak_corners(getattr(tf, name)) for name in PEAKS}
    for p in pts:
        extra = [j for j, e in enumerate(tf.extra_points) if e == p]
        if extra:
            tags.append(("extra", extra[0]))
            continue
        tag = ("derived",)
        for name in PEAKS:  # by position: a foot at opacity 0 may wear the nearest peak's colour
            for c, (d, _op) in enumerate(corners[name]):
                if abs(min(1.0, max(0.0, d)) - p.density) < EPS:
                    tag = ("peak", name, c, corners[name])
                    break
            if tag[0] == "peak":
                break
        tags.append(tag)
    return tags


def _same(e: tuple, p: TFPoint) -> bool:
    pos, rgba = e
    return abs(pos - p.density) < EPS and all(abs(a - b) < EPS for a, b in zip(rgba, (*p.color, p.opacity)))


def drawn(look: Look, meta: dict) -> tuple[TransferFunction, list]:
    """The transfer function the material draws (placed, shifted) and its control points."""
    shown = placed(look, meta).transfer_function
    return shown, control_points(shown.peaks(), shown.extra_points)


def ramp_edit(look: Look, meta: dict, elements: list) -> TransferFunction | None:
    """The look's transfer function changed so that it draws ``elements`` [(position, (r, g, b, a))]
    (a copy), or None when the elements are what the look draws already (or not an edit it can map)."""
    shown, pts = drawn(look, meta)
    if len(elements) == len(pts) and all(_same(e, p) for e, p in zip(elements, pts)):
        return None
    raw = copy.deepcopy(look.transfer_function)
    tf = look.transfer_function
    about = STRETCH_PIVOT

    def back(d: float) -> float:  # a drawn density -> the look's (through shift and stretch)
        return min(1.0, max(0.0, about + (d - tf.shift - about) / tf.stretch))

    if any(p.at for p in raw.extra_points):  # points placed on this scan: edited as drawn, plain densities now
        raw.extra_points = [TFPoint(back(p.density), tuple(p.color), p.opacity) for p in shown.extra_points]

    tags = _tags(shown, pts)
    if len(elements) == len(pts) + 1:  # added: the element that is not in the look
        k = next((i for i, (e, p) in enumerate(zip(elements, pts)) if not _same(e, p)), len(pts))
        pos, rgba = elements[k]
        raw.extra_points.append(TFPoint(back(pos), tuple(rgba[:3]), float(rgba[3])))
        return raw if len(raw.extra_points) <= 16 else None
    if len(elements) == len(pts) - 1:  # deleted: the look's point that is gone
        k = next((i for i, (e, p) in enumerate(zip(elements, pts)) if not _same(e, p)), len(pts) - 1)
        tag = tags[k]
        if tag[0] == "extra":
            raw.extra_points.pop(tag[1])
        elif tag[0] == "peak":
            getattr(raw, tag[1]).opacity = 0.0
        return raw
    if len(elements) != len(pts):
        return None
    changed = False
    for (pos, rgba), p, tag in zip(elements, pts, tags):
        if _same((pos, rgba), p):
            continue
        if tag[0] == "extra":
            raw.extra_points[tag[1]] = TFPoint(back(pos), tuple(rgba[:3]), float(rgba[3]))
            changed = True
        elif tag[0] == "peak":
            changed = _peak_edit(getattr(raw, tag[1]), getattr(shown, tag[1]), tag, pos, rgba, p, back, tf) or changed
    return raw if changed else None


def _peak_edit(
    peak: Any, drawn_peak: Any, tag: tuple, pos: float, rgba: tuple, p: TFPoint, back: Callable, tf: TransferFunction
) -> bool:
    _, _name, c, corners = tag
    if any(abs(a - b) >= EPS for a, b in zip(rgba[:3], p.color)):
        peak.color = tuple(float(v) for v in rgba[:3])
    plateau = [i for i, (_d, op) in enumerate(corners) if op > 0.0]
    if c in plateau and abs(rgba[3] - p.opacity) >= EPS:
        peak.opacity = float(rgba[3])
    if abs(pos - p.density) >= EPS:
        half = drawn_peak.width / 2
        lo, hi = drawn_peak.center - half, drawn_peak.center + half
        if c == plateau[0] and c != plateau[-1]:
            lo = min(pos, hi - 0.005)
        elif c == plateau[-1] and c != plateau[0]:
            hi = max(pos, lo + 0.005)
        else:  # a foot (or a one-corner plateau): the whole peak moves
            lo, hi = lo + (pos - p.density), hi + (pos - p.density)
        peak.at = ""  # dragged: a plain density now
        peak.center = back((lo + hi) / 2)
        peak.width = min(1.0, max(0.005, (hi - lo) / tf.stretch))
    return True
