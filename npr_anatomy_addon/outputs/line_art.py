# SPDX-License-Identifier: GPL-3.0-or-later
"""Line art for illustrators: a layered SVG of each level's visible regions and contour-line strokes,
and the labels' layer.

The route, chosen by measurement (docs: Strokes and labels): the levels' **coverage images** are
rendered like the EXR's level layers (an extra render of a material variant, the same camera and
extinction, each level's emission one colour channel: three levels per render, at an eighth of the
samples) and traced. A sample's level and its occlusion by nearer tissue are the renderer's own, so
the regions and lines sit where the raster shows them, also through translucent context; Blender's
mesh routes (volume to mesh, Line Art, Grease Pencil SVG) would draw isosurfaces the volume rendering
does not show (translucent skin, levels blended over ``level_blend``) and cost a mesh per level.

- **regions** (``svg_regions``): the level's visible area, ``contourpy``'s filled contours of its
  coverage at half its typical (95th percentile) coverage, holes included, as even-odd filled paths in
  the level's colour, as opaque as the level typically shows (``fill-opacity``);
- **lines**: the level's contour lines as the raster draws them, silhouettes and inner lines alike (a
  second variant render, each level's contour weight in one channel), as centre-line strokes
  (``strokes``: thinned, chained into long strokes, on the line's ridge, at its measured width; with
  ``svg_varying_width`` a stroke whose width changes is drawn in runs of their own width), no fill,
  round caps and joins, in the level's contour colour;
- a label level's labels: one sub-layer each, its part of the level's region (the label read at each
  pixel's depth: ``label_image``);
- **labels** (``leaders``): the visible structures' names with leader lines, a top layer;
- the raster image, optionally, embedded at the bottom (``svg_raster``).

Paths are simplified with ``shapely`` (Douglas-Peucker) and written as cubic Bezier curves through the
remaining points (Catmull-Rom; by hand below: no library turns a polyline into SVG curves), so they are
smooth at any zoom. The SVG is plain SVG 1.1 with Inkscape's layer attributes (one
``inkscape:groupmode="layer"`` group per level, named), which Illustrator reads as groups.
"""

from __future__ import annotations

import base64
import os
import sys
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from mathutils import Vector

from ..core.files import replaced_atomically
from ..io import label_maps
from ..io.scan_info import ScanInfo
from ..look.model import placed
from ..scene.scan_object import grid_path, scan_meta
from ..siblings import filtered, handle
from ..volume import label_grids
from ..volume import vdb_grids as vdb
from ..volume.curvature import index_jacobian
from . import exr_layers

SVG = "http://www.w3.org/2000/svg"
INKSCAPE = "http://www.inkscape.org/namespaces/inkscape"
XLINK = "http://www.w3.org/1999/xlink"
SAMPLE_SHARE = 8          # the coverage renders use 1/8 of the render's Cycles samples (at least 4)
SIMPLIFY_PX = 0.25        # Douglas-Peucker tolerance, pixels
MIN_AREA_PX = 4.0         # smaller regions (specks of noise) are dropped
LABEL_SCALE = 0.5         # without an SVG, the labels' coverage renders are at half the width and height
MIN_COVERAGE = 0.05       # a level covering less of a pixel is not drawn there (what shows through nearer tissue)


@dataclass
class LevelArt:
    """One level's traced paths, in pixels (x right, y down, the image's corner at 0, 0)."""

    name: str
    colour: tuple
    line_colour: tuple
    regions: list = field(default_factory=list)     # [(outer ring, [hole rings])], each ring an (n, 2) array
    lines: list = field(default_factory=list)       # the contour lines' centre lines: [strokes.Stroke]
    opacity: float = 1.0                             # how opaque the level shows (its typical coverage)
    labels: list = field(default_factory=list)      # a label level's labels: [(name, colour, regions)]


def coverage_threshold(cov: np.ndarray) -> float:
    """Where a level's region ends: half its typical coverage (the 95th percentile of its covered pixels),
    so a translucent level (skin at 0.1) has a region as an opaque one does, and never below
    MIN_COVERAGE (a level hidden behind nearer opaque tissue has none); 0 for a level not seen."""
    seen = cov[cov > MIN_COVERAGE]
    if seen.size < MIN_AREA_PX:
        return 0.0
    return max(0.5 * float(np.percentile(seen, 95)), MIN_COVERAGE)


def trace(cov: np.ndarray, threshold: float) -> list:
    """The regions of ``cov`` ((h, w), top row first) above ``threshold``: filled contours with their holes,
    [(outer ring, [hole rings])] in pixel coordinates, simplified."""
    import contourpy  # heavy, and only the SVG output needs them: loaded when line art is traced
    import shapely  # (see contourpy)

    if threshold <= 0.0:
        return []
    # pad with a clear border: regions that reach the image's edge are closed along it
    z = np.pad(cov.astype(np.float64), 1)
    gen = contourpy.contour_generator(z=z, name="serial", fill_type=contourpy.FillType.OuterOffset)

    def px(points):   # array index (col, row) of the padded image -> pixel centres of the image
        return np.asarray(points, dtype=np.float64) - 1.0 + 0.5

    regions = []
    points, offsets = gen.filled(threshold, np.inf)
    for pts, offs in zip(points, offsets):
        rings = [px(pts[a:b]) for a, b in zip(offs[:-1], offs[1:])]
        poly = shapely.Polygon(rings[0], rings[1:]).simplify(SIMPLIFY_PX, preserve_topology=True)
        for part in getattr(poly, "geoms", [poly]):
            if part.is_empty or part.area < MIN_AREA_PX:
                continue
            holes = [np.asarray(h.coords) for h in part.interiors if shapely.Polygon(h).area >= MIN_AREA_PX]
            regions.append((np.asarray(part.exterior.coords), holes))
    return regions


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
        ET.SubElement(group, f"{{{SVG}}}path", {"d": " ".join(_path(r) for r in [outer, *holes]),
                                                "fill-rule": "evenodd"})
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
    group = _group(parent, {**attrs, "fill": "none", "stroke": _hex(colour), "stroke-linecap": "round",
                            "stroke-linejoin": "round"})
    for k, st in enumerate(lines):
        runs = _width_runs(st) if varying and not st.closed else []
        if len(runs) > 1:
            sub = _group(group, {"id": f"{attrs['id']}-{k}", **_strength(st)})
            for a, b in runs:
                ET.SubElement(sub, f"{{{SVG}}}path", {"d": _path(st.points[a:b + 1], closed=False),
                                                      "stroke-width": f"{np.mean(st.widths[a:b + 1]):.2f}"})
            continue
        ET.SubElement(group, f"{{{SVG}}}path", {"d": _path(st.points, closed=st.closed),
                                                "stroke-width": f"{st.width:.2f}", **_strength(st)})
    return group


def write_svg(path: str, size: tuple, levels: list, raster_png: str | None = None, title: str = "",
              regions: bool = True, varying: bool = False, labels: Any = None) -> str:
    """The SVG at ``path``: ``size`` = (width, height) pixels = its viewBox; one layer per level of
    ``levels`` (LevelArt, nearest on top: the first level is drawn last), the raster at the bottom;
    ``regions``: the levels' filled regions beneath their lines (translucent as the level shows);
    ``varying``: strokes of varying width; ``labels``: a ``labels.Layout``, drawn in a top ``labels``
    layer (the canvas widened by its margins)."""
    ET.register_namespace("", SVG)
    ET.register_namespace("inkscape", INKSCAPE)
    ET.register_namespace("xlink", XLINK)
    w, h = size
    left, right = (labels.left, labels.right) if labels is not None else (0, 0)
    root = ET.Element(f"{{{SVG}}}svg", {"version": "1.1", "width": f"{left + w + right}", "height": f"{h}",
                                        "viewBox": f"{-left} 0 {left + w + right} {h}"})
    if title:
        ET.SubElement(root, f"{{{SVG}}}title").text = title
    if raster_png:
        layer = _group(root, {f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": "raster", "id": "raster"})
        with open(raster_png, "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        ET.SubElement(layer, f"{{{SVG}}}image", {"x": "0", "y": "0", "width": f"{w}", "height": f"{h}",
                                                 f"{{{XLINK}}}href": f"data:image/png;base64,{data}"})
    for art in reversed(levels):
        lid = _layer_id(art.name)
        layer = _group(root, {"id": lid, f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": art.name})
        if regions:
            _filled(layer, {"id": f"{lid}-regions", f"{{{INKSCAPE}}}label": "regions"}, art.colour, art.regions,
                    art.opacity)
            for label, colour, parts in art.labels:   # a label level: one sub-layer per label
                _filled(layer, {"id": f"{lid}-label-{_layer_id(label)[len('level-'):]}",
                                f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": label}, colour,
                        parts, art.opacity)
        if art.lines:
            _stroked(layer, {"id": f"{lid}-lines", f"{{{INKSCAPE}}}label": "lines"}, art.line_colour, art.lines,
                     varying)
    if labels is not None and labels.labels:
        _labels_layer(root, labels)
    tree = ET.ElementTree(root)
    ET.indent(tree)
    with replaced_atomically(path) as tmp:
        tree.write(tmp, encoding="utf-8", xml_declaration=True)
    return path


def _labels_layer(root: Any, lay: Any) -> None:
    """The top ``labels`` layer: per label a group (named by its text) of its leader line, its anchor dot
    and its text, editable ``<text>`` in the label font's family (sans-serif where it is missing)."""
    px = lay.font_px
    layer = _group(root, {"id": "labels", f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": "labels"})
    ink = "#191919"
    for k, lab in enumerate(lay.labels):
        g = _group(layer, {"id": f"label-{k}", f"{{{INKSCAPE}}}label": lab.text})
        (ax, ay), (qx, qy) = lab.anchor, lab.port
        ET.SubElement(g, f"{{{SVG}}}path", {"d": f"M {ax:.2f},{ay:.2f} L {qx:.2f},{qy:.2f}", "fill": "none",
                                            "stroke": ink, "stroke-width": f"{max(1.0, px / 12):.2f}",
                                            "stroke-linecap": "round", "class": "leader"})
        ET.SubElement(g, f"{{{SVG}}}circle", {"cx": f"{ax:.2f}", "cy": f"{ay:.2f}", "r": f"{max(1.5, px / 7):.2f}",
                                              "fill": ink, "class": "anchor"})
        x0, _, x1, _ = lab.box(px)
        text = ET.SubElement(g, f"{{{SVG}}}text", {
            "x": f"{(x1 if lab.side == 'LEFT' else x0):.2f}", "y": f"{qy + 0.35 * px:.2f}", "font-size": f"{px:.2f}",
            "font-family": "Aileron, Helvetica, Arial, sans-serif", "fill": ink,
            "text-anchor": "end" if lab.side == "LEFT" else "start"})
        text.text = lab.text


def arts(look: Any, coverages: list, line_images: Any = None) -> list:
    """LevelArt of each level of ``look`` from its coverage image (and, for a level with contours, its
    contour lines' image: ``line_images[i]``)."""
    out = []
    for i, (lv, cov) in enumerate(zip(look.levels, coverages)):
        colour = tuple(lv.colour) if lv.own_colour else _tf_colour(look, i)
        art = LevelArt(lv.name, colour, tuple(lv.contours.color))
        art.regions = trace(cov, coverage_threshold(cov))
        seen = cov[cov > MIN_COVERAGE]
        art.opacity = min(1.0, float(np.percentile(seen, 95))) if seen.size else 1.0
        if line_images is not None and lv.contours.enabled:
            # a pixel is on a line where the line covers at least a quarter of what the level typically does
            from . import strokes  # shapely, as contourpy in ``trace``: loaded when line art is made

            art.lines = strokes.centre_lines(line_images[i], max(0.5 * coverage_threshold(cov), MIN_COVERAGE))
        out.append(art)
    return out


def _tf_colour(look: Any, i: int) -> tuple:
    """The transfer function's colour where it is most opaque in level ``i``'s densities (its tissue)."""

    lo, hi = filtered.level_range(look.levels, i)
    tf = look.transfer_function
    colour, _ = max((tf.evaluate(lo + (hi - lo) * k / 63) for k in range(64)), key=lambda ca: ca[1])
    return tuple(colour[:3])


# --------------------------------------------------------------------------------------------
# Rendering the coverage images (Blender)
# --------------------------------------------------------------------------------------------

@contextmanager
def _fewer_samples(scene: Any, scale: float = 1.0):
    """The scene at 1/SAMPLE_SHARE of its samples and ``scale`` of its size, for the coverage renders."""
    cy, r = scene.cycles, scene.render
    saved = cy.samples, r.resolution_percentage
    cy.samples = max(4, saved[0] // SAMPLE_SHARE)
    r.resolution_percentage = max(1, round(saved[1] * scale))
    try:
        yield
    finally:
        cy.samples, r.resolution_percentage = saved


def render_coverages(scene: Any, obj: Any, lines: Any = (), distance: Any = (), scale: float = 1.0) -> dict:
    """{"coverage": [one per level of ``obj``'s material], "lines": {level: ...}, "distance": {level: ...}}
    of (h, w) float32 images, top row first: how much of each pixel the level covers, after the nearer
    tissue in front of it; how much the contour lines of the levels ``lines`` cover; the coverage-weighted
    mean distance from the camera of the levels ``distance``; at ``scale`` of the render's size. Three
    images to a render (``exr_layers.channel_mode``), each at 1/SAMPLE_SHARE of the samples (at least 4:
    fewer made the strokes stray from the raster's lines)."""
    n = handle.NprMaterial(obj.data.materials[0]).level_count
    wanted = [("coverage", i) for i in range(n)] + [("lines", i) for i in lines] + [("distance", i) for i in distance]
    packs = [wanted[k:k + 3] for k in range(0, len(wanted), 3)]
    modes = tuple(exr_layers.channel_mode(p) for p in packs)
    with _fewer_samples(scene, scale):
        layers = exr_layers.render_layers(scene, obj, beauty=False, modes=modes)
    out: dict = {kind: {} for kind in exr_layers.CHANNEL_KINDS}
    for mode, pack in zip(modes, packs):
        for c, (kind, i) in enumerate(pack):
            out[kind][i] = layers[mode][..., c]
    cov = [out["coverage"][i] for i in range(n)]
    dist = {i: d / np.maximum(cov[i], 1e-4) for i, d in out["distance"].items()}
    return {"coverage": cov, "lines": out["lines"], "distance": dist}


def label_image(obj: Any, scene: Any, distance: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(h, w) int32: the label id at each pixel of ``mask``, where its ray is ``distance`` from the camera
    (the level's mean distance there), from the scan's label ids (nearest voxel); -1 elsewhere."""
    h, w = distance.shape
    out = np.full((h, w), -1, np.int32)
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return out
    cam = scene.camera
    frame = [cam.matrix_world @ v for v in cam.data.view_frame(scene=scene)]   # corners: TR, BR, BL, TL
    origin = np.array(cam.matrix_world.translation)
    tr, br, bl, tl = (np.array(v) for v in frame)
    u = (cols + 0.5) / w
    v = (rows + 0.5) / h
    top = tl[None] + (tr - tl)[None] * u[:, None]
    bottom = bl[None] + (br - bl)[None] * u[:, None]
    pts = top + (bottom - top) * v[:, None]                 # on the camera's frame, in world space
    if cam.data.type == "ORTHO":
        fwd = np.array(cam.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0)))
        starts, dirs = pts - fwd * np.dot(pts - origin, fwd)[:, None], np.repeat(fwd[None], len(pts), 0)
    else:
        starts, dirs = np.repeat(origin[None], len(pts), 0), pts - origin
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    world = starts + dirs * distance[rows, cols][:, None]
    to_obj = np.array(obj.matrix_world.inverted())
    local = world @ to_obj[:3, :3].T + to_obj[:3, 3]
    ov = vdb.openvdb_module()
    meta = scan_meta(obj)
    ids_grid = ov.read(grid_path(obj), label_grids.IDS_GRID)
    shape = tuple(int(s) for s in meta["size"][::-1])
    flip = bool(ids_grid["npr_flip"]) if "npr_flip" in ids_grid else False
    ids = vdb.read_array(ids_grid, shape, flip, np.int32)
    # object point -> numpy index [z, y, x]: the grid's own index transform, inverted
    origin_obj = np.array(ids_grid.transform.indexToWorld((0, 0, 0)))
    inv = np.linalg.inv(index_jacobian(ids_grid.transform, flip))
    ijk = np.rint((local - origin_obj) @ inv.T).astype(np.int64)
    inside = np.all((ijk >= 0) & (ijk < np.array(shape)), axis=1)
    out[rows[inside], cols[inside]] = ids[tuple(ijk[inside].T)]
    return out


def split_labels(art: LevelArt, level: Any, cov: np.ndarray, labels: np.ndarray, meta: dict) -> None:
    """A label level's regions, one list per label it holds (the label seen at each pixel)."""
    info = ScanInfo(meta)
    names, colours = info.label_names, info.label_colours
    threshold = coverage_threshold(cov)
    for lid in sorted(label_maps.select(names, level.labels) if names else ()):
        field = np.where(labels == lid, cov, 0.0)
        regions = trace(field, threshold)
        if regions:
            art.labels.append((names.get(lid, f"label {lid}"), colours.get(lid, art.colour), regions))


def export_svg(scene: Any, obj: Any, ill: Any, svg_path: str | None, raster_png: str | None = None) -> str | None:
    """The line art of the illustration just rendered (scene set up for ``ill``) at ``svg_path`` (None:
    only the labels), and, when ``ill.output.labels`` is on, its labels drawn onto ``raster_png`` and into
    the SVG's ``labels`` layer; ``export``'s first value."""
    return export(scene, obj, ill, svg_path, raster_png)[0]


def export(scene: Any, obj: Any, ill: Any, svg_path: str | None, raster_png: str | None = None) -> tuple:
    """(the SVG written or None, the labels' ``leaders.Layout`` or None): ``export_svg``. Without an
    SVG the labels' coverage renders are at LABEL_SCALE of the size."""
    from . import leaders  # shapely, as contourpy in ``trace``: loaded when line art is made

    meta = scan_meta(obj)
    look = placed(ill.look, meta, obj.name)   # the colours as drawn on this scan (label colours)
    by_label = [i for i, lv in enumerate(look.levels) if lv.labels]
    names = ScanInfo(meta).label_names
    labelled = ill.output.labels.enabled and raster_png is not None
    # the labels name the label map's structures wherever a level shows them: every level's labels read
    read = range(len(look.levels)) if labelled and names else by_label
    scale = 1.0 if svg_path else LABEL_SCALE
    lined = [i for i, lv in enumerate(look.levels) if lv.contours.enabled] if svg_path else []
    images = render_coverages(scene, obj, lines=lined, distance=read, scale=scale)
    coverages = images["coverage"]
    ids = {i: label_image(obj, scene, images["distance"][i], coverages[i] > MIN_COVERAGE) for i in read}
    layout = None
    if labelled:
        masks = leaders.structure_masks([lv.name for lv in look.levels], coverages,
                                        [coverage_threshold(c) for c in coverages], ids, names,
                                        {i: label_maps.select(names, look.levels[i].labels) for i in by_label})
        layout = leaders.layout(scene, ill.output.labels, ill.output.dpi, masks, scale, raster_png)
    written = None
    if svg_path:   # written before the labels are drawn onto the PNG it may embed
        h, w = coverages[0].shape
        levels = arts(look, coverages, images.get("lines"))
        for i in by_label:   # a label level's layer gets a sub-layer per label it shows
            split_labels(levels[i], look.levels[i], coverages[i], ids[i], meta)
        out = ill.output
        written = write_svg(svg_path, (w, h), levels, raster_png if out.svg_raster else None,
                            title=os.path.splitext(os.path.basename(svg_path))[0], regions=out.svg_regions,
                            varying=out.svg_varying_width, labels=layout)
    if layout is not None:
        leaders.draw_png(raster_png, layout)
        if layout.dropped:
            print(f"warning: {raster_png}: no room beside the subject for {len(layout.dropped)} labels "
                  f"({', '.join(layout.dropped[:5])}{', ...' if len(layout.dropped) > 5 else ''}): a larger image, "
                  "a smaller [output.labels] font_size or fewer labels", file=sys.stderr)
    return written, layout
