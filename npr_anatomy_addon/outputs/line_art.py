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
  coverage (smoothed: ``smoothed``) at half its typical (95th percentile) coverage, holes included, as
  even-odd filled paths in the level's colour, as opaque as the level typically shows (``fill-opacity``);
- **lines**: the level's contour lines as the raster draws them, silhouettes and inner lines alike (a
  second variant render, each level's contour weight in one channel), as centre-line strokes
  (``strokes``: thinned, chained into long strokes, on the line's ridge, at its measured width; with
  ``svg_varying_width`` a stroke whose width changes is drawn in runs of their own width), no fill,
  round caps and joins, in the level's contour colour;
- a label level's labels: one sub-layer each, its part of the level's region (the label read at each
  pixel's depth: ``label_image``);
- **labels** (``leaders``): the visible structures' names with leader lines, a top layer;
- the raster image, optionally, embedded at the bottom (``svg_raster``).

Paths are simplified with ``shapely`` (Douglas-Peucker); ``svg_writer`` writes them into the layered
SVG document.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from mathutils import Vector

from ..io import label_maps
from ..io.headers import itk
from ..io.scan_info import ScanInfo
from ..look.placement import placed
from ..scene.scan_object import grid_path, scan_meta
from ..siblings import filtered, handle
from ..volume import label_grids
from ..volume import vdb_grids as vdb
from ..volume.curvature import index_jacobian
from . import exr_layers
from .svg_writer import write_svg

# The coverage renders use 1/8 of the quality's Cycles samples (a look's sample factor, for its styles'
# noise, left out), at least MIN_SAMPLES
SAMPLE_SHARE = 8
# The fewest samples per quality whose images were measured as good as more (docs: Strokes and labels):
# below 4 the DRAFT strokes stray from the raster's lines; a FINAL picture's strokes at 2 lie on its
# lines as well as at 4 or 32.
MIN_SAMPLES = {"PREVIEW": 4, "DRAFT": 4, "FINAL": 2}
# The coverage and distance images are smoothed (a Gaussian of this sigma, pixels) before they are
# traced: their sampling noise had eroded small organs' regions (a label level's spleen at 2 samples:
# IoU 0.56 against the spleen rendered alone unsmoothed, 0.63 smoothed; at 4 samples 0.64 and 0.67).
SMOOTH_PX = 0.7
SIMPLIFY_PX = 0.25  # Douglas-Peucker tolerance, pixels
MIN_AREA_PX = 4.0  # smaller regions (specks of noise) are dropped
LABEL_SCALE = 0.5  # without an SVG, the labels' coverage renders are at half the width and height
MIN_COVERAGE = 0.05  # a level covering less of a pixel is not drawn there (what shows through nearer tissue)


@dataclass
class LevelArt:
    """One level's traced paths, in pixels (x right, y down, the image's corner at 0, 0)."""

    name: str
    colour: tuple
    line_colour: tuple
    regions: list = field(default_factory=list)  # [(outer ring, [hole rings])], each ring an (n, 2) array
    lines: list = field(default_factory=list)  # the contour lines' centre lines: [strokes.Stroke]
    opacity: float = 1.0  # how opaque the level shows (its typical coverage)
    labels: list = field(default_factory=list)  # a label level's labels: [(name, colour, regions)]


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

    def px(points):  # array index (col, row) of the padded image -> pixel centres of the image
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


def arts(look: Any, coverages: list, line_images: Any = None) -> list:
    """LevelArt of each level of ``look`` from its coverage image (and, for a level with contours, its
    contour lines' image: ``line_images[i]``)."""
    out = []
    for i, (lv, cov) in enumerate(zip(look.levels, coverages)):
        art = LevelArt(lv.name, level_colour(look, i), tuple(lv.contours.color))
        art.regions = trace(cov, coverage_threshold(cov))
        seen = cov[cov > MIN_COVERAGE]
        art.opacity = min(1.0, float(np.percentile(seen, 95))) if seen.size else 1.0
        if line_images is not None and lv.contours.enabled:
            # a pixel is on a line where the line covers at least a quarter of what the level typically does
            from . import strokes  # shapely, as contourpy in ``trace``: loaded when line art is made

            art.lines = strokes.centre_lines(line_images[i], max(0.5 * coverage_threshold(cov), MIN_COVERAGE))
        out.append(art)
    return out


def level_colour(look: Any, i: int) -> tuple:
    """The colour level ``i`` shows in: its own, else the transfer function's where it is most opaque."""
    lv = look.levels[i]
    return tuple(lv.colour[:3]) if lv.own_colour else _tf_colour(look, i)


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
def _fewer_samples(scene: Any, quality: str, scale: float = 1.0, sample_factor: float = 1.0):
    """The scene at 1/SAMPLE_SHARE of its samples over the look's ``sample_factor`` (at least
    ``quality``'s MIN_SAMPLES) and ``scale`` of its size, for the coverage renders."""
    cy, r = scene.cycles, scene.render
    saved = cy.samples, r.resolution_percentage
    cy.samples = max(MIN_SAMPLES.get(quality, 4), int(saved[0] / (SAMPLE_SHARE * max(1.0, sample_factor))))
    r.resolution_percentage = max(1, round(saved[1] * scale))
    try:
        yield
    finally:
        cy.samples, r.resolution_percentage = saved


def render_coverages(
    scene: Any,
    obj: Any,
    lines: Any = (),
    distance: Any = (),
    scale: float = 1.0,
    quality: str = "DRAFT",
    sample_factor: float = 1.0,
) -> dict:
    """{"coverage": [one per level of ``obj``'s material], "lines": {level: ...}, "distance": {level: ...}}
    of (h, w) float32 images, top row first: how much of each pixel the level covers, after the nearer
    tissue in front of it; how much the contour lines of the levels ``lines`` cover; the coverage-weighted
    mean distance from the camera of the levels ``distance``; at ``scale`` of the render's size. Three
    images to a render (``exr_layers.channel_mode``), each at 1/SAMPLE_SHARE of the samples over the
    look's ``sample_factor`` (at least MIN_SAMPLES of the render's ``quality``: fewer made the strokes
    stray from the raster's lines); the coverage and distances smoothed (``smoothed``)."""
    n = handle.NprMaterial(obj.data.materials[0]).level_count
    wanted = [("coverage", i) for i in range(n)] + [("lines", i) for i in lines] + [("distance", i) for i in distance]
    packs = [wanted[k : k + 3] for k in range(0, len(wanted), 3)]
    modes = tuple(exr_layers.channel_mode(p) for p in packs)
    with _fewer_samples(scene, quality, scale, sample_factor):
        layers = exr_layers.render_layers(scene, obj, beauty=False, modes=modes)
    out: dict = {kind: {} for kind in exr_layers.CHANNEL_KINDS}
    for mode, pack in zip(modes, packs):
        for c, (kind, i) in enumerate(pack):
            out[kind][i] = layers[mode][..., c]
    cov = [smoothed(out["coverage"][i]) for i in range(n)]
    # the coverage-weighted mean distance over the same neighbourhood: the smoothed sums' ratio
    dist = {i: smoothed(d) / np.maximum(cov[i], 1e-4) for i, d in out["distance"].items()}
    return {"coverage": cov, "lines": out["lines"], "distance": dist}


def smoothed(image: np.ndarray) -> np.ndarray:
    """``image`` ((h, w) float32) under a Gaussian of SMOOTH_PX pixels: less sampling noise at a region's
    edge, the edge itself where it was (at half its height)."""
    if SMOOTH_PX <= 0.0 or min(image.shape) < 4:  # (ITK's recursive Gaussian needs 4 pixels a side)
        return image
    sitk = itk()
    return sitk.GetArrayFromImage(sitk.SmoothingRecursiveGaussian(sitk.GetImageFromArray(image), SMOOTH_PX))


def label_image(obj: Any, scene: Any, distance: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(h, w) int32: the label id at each pixel of ``mask``, where its ray is ``distance`` from the camera
    (the level's mean distance there), from the scan's label ids (nearest voxel); -1 elsewhere."""
    h, w = distance.shape
    out = np.full((h, w), -1, np.int32)
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return out
    cam = scene.camera
    frame = [cam.matrix_world @ v for v in cam.data.view_frame(scene=scene)]  # corners: TR, BR, BL, TL
    origin = np.array(cam.matrix_world.translation)
    tr, br, bl, tl = (np.array(v) for v in frame)
    u = (cols + 0.5) / w
    v = (rows + 0.5) / h
    top = tl[None] + (tr - tl)[None] * u[:, None]
    bottom = bl[None] + (br - bl)[None] * u[:, None]
    pts = top + (bottom - top) * v[:, None]  # on the camera's frame, in world space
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
    look = placed(ill.look, meta, obj.name)  # the colours as drawn on this scan (label colours)
    by_label = [i for i, lv in enumerate(look.levels) if lv.labels]
    names = ScanInfo(meta).label_names
    labelled = ill.output.labels.enabled and raster_png is not None
    # the labels name the label map's structures wherever a level shows them: every level's labels read
    read = range(len(look.levels)) if labelled and names else by_label
    scale = 1.0 if svg_path else LABEL_SCALE
    lined = [i for i, lv in enumerate(look.levels) if lv.contours.enabled] if svg_path else []
    images = render_coverages(scene, obj, lined, read, scale, look.render.quality, look.sample_factor())
    coverages = images["coverage"]
    ids = {i: label_image(obj, scene, images["distance"][i], coverages[i] > MIN_COVERAGE) for i in read}
    layout = None
    if labelled:
        masks = leaders.structure_masks(
            [lv.name for lv in look.levels],
            coverages,
            [coverage_threshold(c) for c in coverages],
            ids,
            names,
            {i: label_maps.select(names, look.levels[i].labels) for i in by_label},
        )
        layout = leaders.layout(scene, ill.output.labels, ill.output.dpi, masks, scale, raster_png)
    written = None
    if svg_path:  # written before the labels are drawn onto the PNG it may embed
        written = _write(svg_path, look, meta, images, ids, ill.output, raster_png, layout)
    if layout is not None:
        leaders.draw_png(raster_png, layout)
        _warn_dropped(raster_png, layout.dropped)
    return written, layout


def _write(
    svg_path: str, look: Any, meta: dict, images: dict, ids: dict, out: Any, raster_png: str | None, layout: Any
) -> str:
    """The SVG of the traced levels (a label level's layer with a sub-layer per label it shows)."""
    coverages = images["coverage"]
    h, w = coverages[0].shape
    levels = arts(look, coverages, images.get("lines"))
    for i, lv in enumerate(look.levels):
        if lv.labels:
            split_labels(levels[i], lv, coverages[i], ids[i], meta)
    return write_svg(
        svg_path,
        (w, h),
        levels,
        raster_png if out.svg_raster else None,
        title=os.path.splitext(os.path.basename(svg_path))[0],
        regions=out.svg_regions,
        varying=out.svg_varying_width,
        labels=layout,
    )


def _warn_dropped(raster_png: str, dropped: list) -> None:
    """One warning line naming the labels no room was found for."""
    if dropped:
        print(
            f"warning: {raster_png}: no room beside the subject for {len(dropped)} labels "
            f"({', '.join(dropped[:5])}{', ...' if len(dropped) > 5 else ''}): a larger image, "
            "a smaller [output.labels] font_size or fewer labels",
            file=sys.stderr,
        )
