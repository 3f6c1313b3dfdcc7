# SPDX-License-Identifier: GPL-3.0-or-later
"""Line art for illustrators: a layered SVG of each level's visible regions and outlines.

The route, chosen by measurement (README: Line art): the levels' **coverage images** are rendered
like the EXR's level layers (an extra render of a material variant, the same camera and extinction,
each level's emission one colour channel: three levels per render, at an eighth of the samples) and
traced. A sample's level and its occlusion by nearer tissue are the renderer's own, so the regions
and lines sit where the raster shows them; Blender's mesh routes (volume to mesh, Line Art, Grease
Pencil SVG) would draw isosurfaces the volume rendering does not show (translucent skin, levels
blended over ``level_blend``) and cost a mesh per level.

- **regions**: the level's visible area, ``contourpy``'s filled contours of its coverage at half its
  typical (95th percentile) coverage, holes included, as even-odd filled paths in the level's colour;
- **outlines**: the level's contour lines as the raster draws them, silhouettes and inner lines alike
  (a second variant render, each level's contour weight in one channel, traced the same way), filled
  in the contour colour: the lines keep the width and place they have in the image (tested against
  the raster). The regions' own edges are not stroked: on a translucent context they are no edge the
  raster shows (on the CT head only 55% of them lay within 1.5 px of one);
- a label level's labels: one sub-layer each, its part of the level's region (the label read at each
  pixel's depth: ``label_image``);
- the raster image, optionally, embedded at the bottom (``svg_raster``).

Paths are simplified with ``shapely`` (Douglas-Peucker, a quarter pixel) and written as cubic Bezier
curves through the remaining points (Catmull-Rom; by hand below: no library turns a polyline into SVG
curves), so they are smooth at any zoom. The SVG is plain SVG 1.1 with Inkscape's layer attributes
(one ``inkscape:groupmode="layer"`` group per level, named), which Illustrator reads as groups.
"""

from __future__ import annotations

import base64
import os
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
MIN_COVERAGE = 0.05       # a level covering less of a pixel is not drawn there (what shows through nearer tissue)


@dataclass
class LevelArt:
    """One level's traced paths, in pixels (x right, y down, the image's corner at 0, 0)."""

    name: str
    colour: tuple
    line_colour: tuple
    regions: list = field(default_factory=list)     # [(outer ring, [hole rings])], each ring an (n, 2) array
    outlines: list = field(default_factory=list)    # the contour lines' areas, as regions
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


def _path(ring: np.ndarray) -> str:
    """SVG path data of the closed ring through the points of ``ring``: cubic Beziers of the Catmull-Rom
    spline (tangent at a point = (next - previous) / 2, control points a third of the way along it)."""
    pts = np.asarray(ring, dtype=np.float64)
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    n = len(pts)
    if n < 3:
        return "M " + " L ".join(f"{x:.2f},{y:.2f}" for x, y in pts) + " Z"
    tangent = (np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)) / 2.0
    segs = [f"M {pts[0, 0]:.2f},{pts[0, 1]:.2f}"]
    for i in range(n):
        j = (i + 1) % n
        c1, c2 = pts[i] + tangent[i] / 3.0, pts[j] - tangent[j] / 3.0
        segs.append(f"C {c1[0]:.2f},{c1[1]:.2f} {c2[0]:.2f},{c2[1]:.2f} {pts[j, 0]:.2f},{pts[j, 1]:.2f}")
    return " ".join(segs) + " Z"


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


def _filled(parent: Any, attrs: dict, colour: tuple, regions: list) -> Any:
    """A group of even-odd filled paths in ``colour``, one per region (its outer ring and holes)."""
    group = _group(parent, {**attrs, "fill": _hex(colour), "stroke": "none"})
    for outer, holes in regions:
        ET.SubElement(group, f"{{{SVG}}}path", {"d": " ".join(_path(r) for r in [outer, *holes]),
                                                "fill-rule": "evenodd"})
    return group


def write_svg(path: str, size: tuple, levels: list, raster_png: str | None = None, title: str = "") -> str:
    """The SVG at ``path``: ``size`` = (width, height) pixels = its viewBox; one layer per level of
    ``levels`` (LevelArt, nearest on top: the first level is drawn last), the raster at the bottom."""
    ET.register_namespace("", SVG)
    ET.register_namespace("inkscape", INKSCAPE)
    ET.register_namespace("xlink", XLINK)
    w, h = size
    root = ET.Element(f"{{{SVG}}}svg", {"version": "1.1", "width": f"{w}", "height": f"{h}",
                                        "viewBox": f"0 0 {w} {h}"})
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
        _filled(layer, {"id": f"{lid}-regions", f"{{{INKSCAPE}}}label": "regions"}, art.colour, art.regions)
        for label, colour, regions in art.labels:   # a label level: one sub-layer per label
            _filled(layer, {"id": f"{lid}-label-{_layer_id(label)[len('level-'):]}",
                            f"{{{INKSCAPE}}}groupmode": "layer", f"{{{INKSCAPE}}}label": label}, colour, regions)
        if art.outlines:
            _filled(layer, {"id": f"{lid}-outlines", f"{{{INKSCAPE}}}label": "outlines"}, art.line_colour,
                    art.outlines)
    tree = ET.ElementTree(root)
    ET.indent(tree)
    with replaced_atomically(path) as tmp:
        tree.write(tmp, encoding="utf-8", xml_declaration=True)
    return path


def arts(look: Any, coverages: list, line_images: list | None = None) -> list:
    """LevelArt of each level of ``look`` from its coverage image (and its contour lines' image)."""
    out = []
    for i, (lv, cov) in enumerate(zip(look.levels, coverages)):
        colour = tuple(lv.colour) if lv.own_colour else _tf_colour(look, i)
        art = LevelArt(lv.name, colour, tuple(lv.contours.color))
        art.regions = trace(cov, coverage_threshold(cov))
        if line_images is not None and lv.contours.enabled:
            # a pixel is on a line where the line covers at least a quarter of what the level typically does
            art.outlines = trace(line_images[i], max(0.5 * coverage_threshold(cov), MIN_COVERAGE))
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
def _fewer_samples(scene: Any):
    cy = scene.cycles
    saved = cy.samples
    cy.samples = max(4, saved // SAMPLE_SHARE)
    try:
        yield
    finally:
        cy.samples = saved


def render_coverages(scene: Any, obj: Any, lines: bool = False, distance: bool = False) -> dict:
    """{"coverage", "lines", "distance"}: lists of (h, w) float32 images, one per level of ``obj``'s
    material, top row first: how much of each pixel the level covers, after the nearer tissue in front
    of it; (``lines``) how much its contour lines cover; (``distance``) its coverage-weighted mean
    distance from the camera."""

    n = handle.NprMaterial(obj.data.materials[0]).level_count
    groups = range((n + 2) // 3)
    kinds = ["coverage"] + (["lines"] if lines else []) + (["distance"] if distance else [])
    with _fewer_samples(scene):
        layers = exr_layers.render_layers(scene, obj, beauty=False,
                                          modes=tuple(f"{kind}:{k}" for kind in kinds for k in groups))
    out = {kind: [layers[f"{kind}:{i // 3}"][..., i % 3] for i in range(n)] for kind in kinds}
    if distance:
        out["distance"] = [d / np.maximum(c, 1e-4) for d, c in zip(out["distance"], out["coverage"])]
    return out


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


def export_svg(scene: Any, obj: Any, ill: Any, svg_path: str, raster_png: str | None = None) -> str:
    """The line art of the illustration just rendered (scene set up for ``ill``) at ``svg_path``."""
    meta = scan_meta(obj)
    look = placed(ill.look, meta, obj.name)   # the colours as drawn on this scan (label colours)
    by_label = [i for i, lv in enumerate(look.levels) if lv.labels]
    images = render_coverages(scene, obj, lines=any(lv.contours.enabled for lv in look.levels),
                              distance=bool(by_label))
    coverages = images["coverage"]
    h, w = coverages[0].shape
    levels = arts(look, coverages, images.get("lines"))
    for i in by_label:   # a label level's layer gets a sub-layer per label it shows
        cov = coverages[i]
        ids = label_image(obj, scene, images["distance"][i], cov > MIN_COVERAGE)
        split_labels(levels[i], look.levels[i], cov, ids, meta)
    return write_svg(svg_path, (w, h), levels, raster_png if ill.output.svg_raster else None,
                     title=os.path.splitext(os.path.basename(svg_path))[0])
