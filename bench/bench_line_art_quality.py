# SPDX-License-Identifier: GPL-3.0-or-later
"""Line-art quality against its samples: ``python bench/bench_line_art_quality.py [--samples 1,2,4]
[--smooth 0,0.7] [--size 256] [--scan head|abdomen|both]``.

The line art's coverage and line images are renders at few samples (``line_art.MIN_SAMPLES``) whose
coverage is smoothed (``line_art.SMOOTH_PX``); this measures what each setting gives:

- the bundled CThead, default look, Cycles FINAL at ``--size``: the bone's strokes against the strokes
  of a 32-sample line-art render, precision (the share of the strokes' centre-line points, every 0.5 px,
  within 1.5 px of the reference strokes' centre lines, and within 1.5 px of them as drawn, at their
  width) and recall (the converse); the share of the centre lines within 1.5 px of the picture's lines
  and edges (as the CT head test finds them); the strokes' count and length;
- the shared abdomen CT and its segmentation, one label level of liver, spleen and kidneys at 128²
  (as ``test_line_art_of_a_label_level_has_a_sub_layer_per_label_where_it_is_drawn``): the liver's and
  the spleen's part of the level's region (its coverage over the region's threshold, where the label
  read at the level's depth is the organ) against the organ rendered alone (alpha over half): IoU.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def _args():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", default="1,2,4")
    ap.add_argument("--smooth", default="0,0.7")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--scan", choices=("head", "abdomen", "both"), default="both")
    ap.add_argument("--shared", default=os.path.join(os.path.dirname(ROOT), "shared", "data"))
    return ap.parse_args()


def _points(strokes) -> tuple:
    """The strokes' centre-line points every 0.5 px, (n, 2), and each one's stroke width, (n,)."""
    import shapely

    pts, widths = [np.zeros((0, 2))], [np.zeros(0)]
    for s in strokes:
        line = shapely.LineString(np.vstack([s.points, s.points[:1]]) if s.closed else s.points)
        d = np.arange(0.0, line.length + 1e-9, 0.5)
        pts.append(shapely.get_coordinates(shapely.line_interpolate_point(line, d)))
        widths.append(np.full(len(d), s.width))
    return np.vstack(pts), np.concatenate(widths)


def _near(a: tuple, b: tuple, px: float = 1.5) -> tuple:
    """The shares of points ``a`` within ``px`` of a centre-line point of ``b``, and within ``px`` of
    ``b``'s strokes as drawn (their width)."""
    if len(a[0]) == 0 or len(b[0]) == 0:
        return 0.0, 0.0
    d = np.linalg.norm(a[0][:, None, :] - b[0][None, :, :], axis=2)
    return float((d.min(axis=1) <= px).mean()), float(((d - 0.5 * b[1][None]).min(axis=1) <= px).mean())


def _shown(png: str) -> np.ndarray:
    """The distance (px) to the picture's lines and edges, as the CT head test finds them: its dark
    pixels (below half its bright tissue's lightness) or its strongest fifth of colour gradients."""
    import SimpleITK as sitk
    from PIL import Image

    px = np.asarray(Image.open(png).convert("RGBA")).astype(np.float64)
    c = px[..., :3] / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    light = lin @ np.array([0.2126, 0.7152, 0.0722])
    dark = (light < 0.5 * np.percentile(light[px[..., 3] > 200], 90)) & (px[..., 3] > 128)
    grey = sitk.GetImageFromArray((lin * px[..., 3:] / 255.0).mean(axis=2))
    grad = sitk.GetArrayFromImage(sitk.GradientMagnitudeRecursiveGaussian(grey, 0.7))
    shown = dark | (grad > np.percentile(grad[px[..., 3] > 50], 80))
    dist = sitk.SignedMaurerDistanceMap(
        sitk.GetImageFromArray(shown.astype(np.uint8)),
        insideIsPositive=False,
        squaredDistance=False,
        useImageSpacing=False,
    )
    return sitk.GetArrayFromImage(dist)


def _stage(prepared, look, size):
    import bpy

    from npr_anatomy_addon.render import engine as render_mod
    from npr_anatomy_addon.scene import camera as camera_mod
    from npr_anatomy_addon.scene import scan_object

    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    obj = scan_object.create_scan_object(prepared, look=look)
    sc.render.resolution_x = sc.render.resolution_y = size
    camera_mod.frame_camera(sc, obj, "ANTERIOR")
    render_mod.configure_render(sc, obj, "FINAL", "CYCLES", look)
    return sc, obj


def _settings(args):
    return [(int(n), float(s)) for n in args.samples.split(",") for s in args.smooth.split(",")]


def head(args) -> None:
    """The CT head's bone strokes against 32 samples' strokes."""
    import bpy  # noqa: F401  (first: it brings mathutils, which line_art needs)

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.samples import SAMPLES
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.outputs import line_art
    from npr_anatomy_addon.render import engine as render_mod
    from npr_anatomy_addon.volume import pipeline

    s = SAMPLES["CT_HEAD"]
    look = Look().validate()
    sc, obj = _stage(pipeline.prepare_volume(s.path, ImportSettings(modality=s.modality)), look, args.size)
    png = os.path.join(tempfile.mkdtemp(prefix="npr-bench-quality-"), "head.png")
    render_mod.render_to_file(sc, png)
    dist = _shown(png)

    def bone_strokes(samples, smooth):
        line_art.MIN_SAMPLES["FINAL"], line_art.SMOOTH_PX = samples, smooth
        sc.cycles.samples = 8  # under the floor: the floor decides
        images = line_art.render_coverages(sc, obj, lines=[0], quality="FINAL")
        return line_art.arts(look, images["coverage"], images["lines"])[0].lines

    ref = _points(bone_strokes(32, 0.7))
    for samples, smooth in _settings(args):
        strokes = bone_strokes(samples, smooth)
        pts = _points(strokes)
        (p, pw), (r, rw) = _near(pts, ref), _near(ref, pts)
        ij = np.clip(np.rint(pts[0] - 0.5).astype(int), 0, args.size - 1)
        on = (dist[ij[:, 1], ij[:, 0]] <= 1.5).mean() if len(ij) else 0.0
        print(
            f"CT head {args.size}², FINAL, {samples} samples, smoothed {smooth} px: bone strokes' centre lines "
            f"against 32 samples': precision {p:.1%}, recall {r:.1%}; against the strokes as drawn: precision "
            f"{pw:.1%}, recall {rw:.1%}; on the picture's lines {on:.1%}; {len(strokes)} strokes, "
            f"{len(pts[0]) / 2:.0f} px",
            flush=True,
        )


def abdomen(args) -> None:
    """The organs level's liver and spleen regions against each organ rendered alone."""
    from PIL import Image

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.scan_info import ScanInfo
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.outputs import line_art
    from npr_anatomy_addon.render import engine as render_mod
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.scene.scan_object import scan_meta
    from npr_anatomy_addon.volume import pipeline

    ct = os.path.join(args.shared, "ct_abdomen", "example_ct.nii.gz")
    seg = os.path.join(args.shared, "ct_abdomen", "example_seg.nii.gz")
    organs = {"name": "organs", "labels": "liver | spleen | kidney_*", "own_colour": True}
    organs.update(colour=[0.7, 0.3, 0.25], opacity=1.0, shading="PHONG")
    look = Look.from_dict({"levels": [organs], "transfer_function": {"skin": {"opacity": 0.0}}}).validate()
    sc, obj = _stage(pipeline.prepare_volume(ct, ImportSettings(), labels=seg), look, 128)
    tmp = tempfile.mkdtemp(prefix="npr-bench-quality-")
    names = {v: k for k, v in ScanInfo(scan_meta(obj)).label_names.items()}

    def rendered(lk):  # as the test renders: DRAFT
        scan_object.apply_look(obj, lk)
        render_mod.configure_render(sc, obj, "DRAFT", "CYCLES", lk)
        render_mod.render_to_file(sc, os.path.join(tmp, "r.png"))
        return np.asarray(Image.open(os.path.join(tmp, "r.png")).convert("RGBA"))[..., 3] > 128

    alone = {}
    for name in ("liver", "spleen"):
        only = look.copy()
        only.labels.hidden = f"all, unlabelled, -{name}"
        alone[name] = rendered(only.validate())
    rendered(look)
    for samples, smooth in _settings(args):
        line_art.MIN_SAMPLES["FINAL"], line_art.SMOOTH_PX = samples, smooth
        images = line_art.render_coverages(sc, obj, distance=[0], quality="FINAL")
        cov = images["coverage"][0]
        ids = line_art.label_image(obj, sc, images["distance"][0], cov > line_art.MIN_COVERAGE)
        region = cov > line_art.coverage_threshold(cov)
        ious = []
        for name in ("liver", "spleen"):
            part = region & (ids == names[name])
            ious.append(f"{name} {(part & alone[name]).sum() / max(1, (part | alone[name]).sum()):.3f}")
        print(f"abdomen organs 128², {samples} samples, smoothed {smooth} px: IoU {', '.join(ious)}", flush=True)


if __name__ == "__main__":
    a = _args()
    if a.scan in ("head", "both"):
        head(a)
    if a.scan in ("abdomen", "both"):
        abdomen(a)
