# SPDX-License-Identifier: GPL-3.0-or-later
"""The line art's SVG document: one Inkscape layer per level (its filled regions, a sub-layer per label,
its centre-line strokes), the raster embedded at the bottom, the labels' layer on top.

Paths are written as cubic Bezier curves through the simplified points (Catmull-Rom; by hand: no library
turns a polyline into SVG curves), so they are smooth at any zoom. Plain SVG 1.1 with Inkscape's layer
attributes (one ``inkscape:groupmode="layer"`` group per level, named), which Illustrator reads as groups.
No Blender.
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np

from ..core.files import replaced_atomically

SVG = "http://www.w3.org/2000/svg"
INKSCAPE = "http://www.inkscape.org/namespaces/inkscape"
XLINK = "http://www.w3.org/1999/xlink"


def write_svg(
    path: str,
    size: tuple,
    levels: list,
    raster_png: str | None = None,
    title: str = "",
    regions: bool = True,
    varying: bool = False,
    labels: Any = None,
) -> str:
    """The SVG at ``path``: ``size`` = (width, height) pixels = its viewBox; one layer per level of
    ``levels`` (``line_art.LevelArt``, nearest on top: the first level is drawn last), the raster at the
    bottom; ``regions``: the levels' filled regions beneath their lines (translucent as the level shows);
    ``varying``: strokes of varying width; ``labels``: a ``labels.Layout``, drawn in a top ``labels``
    layer (the canvas widened by its margins)."""
    ET.register_namespace("", SVG)
    ET.register_namespace("inkscape", INKSCAPE)
    ET.register_namespace("xlink", XLINK)
    w, h = size
    left, right = (labels.left, labels.right) if labels is not None else (0, 0)
    root = ET.Element(
        f"{{{SVG}}}svg",
        {
            "version": "1.1",
            "width": f"{left + w + right}",
            "height": f"{h}",
            "viewBox": f"{-left} 0 {left + w + right} {h}",
        },
    )
    if title:
        ET.SubElement(root, f"{{{SVG}}}title").text = title
    if raster_png:
        _raster_layer(root, raster_png, size)
    for art in reversed(levels):
        _level_layer(root, art, regions, varying)
    if labels is not None and labels.labels:
        _labels_layer(root, labels)
    tree = ET.ElementTree(root)
    ET.indent(tree)
    with replaced_atomically(path) as tmp:
        tree.write(tmp, encoding="utf-8", xml_declaration=True)
    return path


def _raster_layer(root: Any, raster_png: str, size: tuple) -> None:
    """The bottom ``raster`` layer: the PNG embedded as a data URI, covering the image's pixels."""
    w, h = size
    layer = _group(root, {f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": "raster", "id": "raster"})
    with open(raster_png, "rb") as f:
        data = base64.b64encode(f.read()).decode("ascii")
    ET.SubElement(
        layer,
        f"{{{SVG}}}image",
        {"x": "0", "y": "0", "width": f"{w}", "height": f"{h}", f"{{{XLINK}}}href": f"data:image/png;base64,{data}"},
    )


def _level_layer(root: Any, art: Any, regions: bool, varying: bool) -> None:
    """One level's layer: its regions (a label level: a sub-layer per label), then its lines."""
    lid = _layer_id(art.name)
    layer = _group(root, {"id": lid, f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": art.name})
    if regions:
        _filled(
            layer, {"id": f"{lid}-regions", f"{{{INKSCAPE}}}label": "regions"}, art.colour, art.regions, art.opacity
        )
        for label, colour, parts in art.labels:  # a label level: one sub-layer per label
            _filled(
                layer,
                {
                    "id": f"{lid}-label-{_layer_id(label)[len('level-') :]}",
                    f"{{{INKSCAPE}}}groupmode": "layer",
                    f"{{{INKSCAPE}}}label": label,
                },
                colour,
                parts,
                art.opacity,
            )
    if art.lines:
        _stroked(layer, {"id": f"{lid}-lines", f"{{{INKSCAPE}}}label": "lines"}, art.line_colour, art.lines, varying)


def _path(ring: np.ndarray, closed: bool = True) -> str:
    """SVG path data through the points of ``ring`` (closed, or an open line): cubic Beziers of the
    Catmull-Rom spline (tangent at a point = (next - previous) / 2, one-sided at an open line's ends,
    control points a third of the way along it)."""
    pts = np.asarray(ring, dtype=np.float64)
    if closed and len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    n = len(pts)
    if n < 3:
        return "M " + " L ".join(f"{x:.2f},{y:.2f}" for x, y in pts) + (" Z" if closed else "")
    if closed:
        tangent = (np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)) / 2.0
    else:
        tangent = np.gradient(pts, axis=0)
    segs = [f"M {pts[0, 0]:.2f},{pts[0, 1]:.2f}"]
    for i in range(n if closed else n - 1):
        j = (i + 1) % n
        c1, c2 = pts[i] + tangent[i] / 3.0, pts[j] - tangent[j] / 3.0
        segs.append(f"C {c1[0]:.2f},{c1[1]:.2f} {c2[0]:.2f},{c2[1]:.2f} {pts[j, 0]:.2f},{pts[j, 1]:.2f}")
    return " ".join(segs) + (" Z" if closed else "")


def _hex(c: tuple) -> str:
    """sRGB hex of a linear (scene-referred) colour, as the render's view transform shows it."""

    def enc(v):
        v = min(max(float(v), 0.0), 1.0)
        return 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055

    return "#" + "".join(f"{int(round(enc(v) * 255)):02x}" for v in c[:3])


def _layer_id(name: str) -> str:
    return "level-" + "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)


def _group(parent: Any, attrs: dict) -> Any:
    return ET.SubElement(parent, f"{{{SVG}}}g", attrs)


def _filled(parent: Any, attrs: dict, colour: tuple, regions: list, opacity: float = 1.0) -> Any:
    """A group of even-odd filled paths in ``colour``, one per region (its outer ring and holes)."""
    extra = {"fill-opacity": f"{opacity:.3g}"} if opacity < 0.995 else {}
    group = _group(parent, {**attrs, "fill": _hex(colour), "stroke": "none", **extra})
    for outer, holes in regions:
        ET.SubElement(
            group, f"{{{SVG}}}path", {"d": " ".join(_path(r) for r in [outer, *holes]), "fill-rule": "evenodd"}
        )
    return group


def _width_runs(stroke: Any) -> list:
    """(first, last) point index of the runs of a stroke whose widths stay within 20% of the run's
    first width: a stroke of varying width is drawn as these runs, each at its own width."""
    runs, start = [], 0
    w = stroke.widths
    for i in range(1, len(w)):
        if abs(w[i] - w[start]) > 0.2 * w[start]:
            runs.append((start, i))
            start = i
    if start < len(w) - 1 or not runs:
        runs.append((start, len(w) - 1))
    return runs


def _strength(stroke: Any) -> dict:
    """A stroke's ``stroke-opacity`` where the raster draws its line faintly (its strength under 1)."""
    return {"stroke-opacity": f"{max(stroke.strength, 0.1):.2f}"} if stroke.strength < 0.95 else {}


def _stroked(parent: Any, attrs: dict, colour: tuple, lines: list, varying: bool = False) -> Any:
    """A group of centre-line strokes (``strokes.Stroke``): no fill, round caps and joins, each path at
    its stroke's measured width; ``varying``: a stroke whose width changes is a group of runs."""
    group = _group(
        parent, {**attrs, "fill": "none", "stroke": _hex(colour), "stroke-linecap": "round", "stroke-linejoin": "round"}
    )
    for k, st in enumerate(lines):
        runs = _width_runs(st) if varying and not st.closed else []
        if len(runs) > 1:
            sub = _group(group, {"id": f"{attrs['id']}-{k}", **_strength(st)})
            for a, b in runs:
                ET.SubElement(
                    sub,
                    f"{{{SVG}}}path",
                    {
                        "d": _path(st.points[a : b + 1], closed=False),
                        "stroke-width": f"{np.mean(st.widths[a : b + 1]):.2f}",
                    },
                )
            continue
        ET.SubElement(
            group,
            f"{{{SVG}}}path",
            {"d": _path(st.points, closed=st.closed), "stroke-width": f"{st.width:.2f}", **_strength(st)},
        )
    return group


def _labels_layer(root: Any, lay: Any) -> None:
    """The top ``labels`` layer: per label a group (named by its text) of its leader line, its anchor dot
    and its text, editable ``<text>`` in the label font's family (sans-serif where it is missing)."""
    px = lay.font_px
    layer = _group(root, {"id": "labels", f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": "labels"})
    ink = "#191919"
    for k, lab in enumerate(lay.labels):
        g = _group(layer, {"id": f"label-{k}", f"{{{INKSCAPE}}}label": lab.text})
        (ax, ay), (qx, qy) = lab.anchor, lab.port
        ET.SubElement(
            g,
            f"{{{SVG}}}path",
            {
                "d": f"M {ax:.2f},{ay:.2f} L {qx:.2f},{qy:.2f}",
                "fill": "none",
                "stroke": ink,
                "stroke-width": f"{max(1.0, px / 12):.2f}",
                "stroke-linecap": "round",
                "class": "leader",
            },
        )
        ET.SubElement(
            g,
            f"{{{SVG}}}circle",
            {"cx": f"{ax:.2f}", "cy": f"{ay:.2f}", "r": f"{max(1.5, px / 7):.2f}", "fill": ink, "class": "anchor"},
        )
        x0, _, x1, _ = lab.box(px)
        text = ET.SubElement(
            g,
            f"{{{SVG}}}text",
            {
                "x": f"{(x1 if lab.side == 'LEFT' else x0):.2f}",
                "y": f"{qy + 0.35 * px:.2f}",
                "font-size": f"{px:.2f}",
                "font-family": "Aileron, Helvetica, Arial, sans-serif",
                "fill": ink,
                "text-anchor": "end" if lab.side == "LEFT" else "start",
            },
        )
        text.text = lab.text
