# SPDX-License-Identifier: GPL-3.0-or-later
"""How legible the whole-head MRI look is: ``python bench/bench_brain_look.py [--size 384] [--engine CYCLES]
[--look sample_configs/mri_head_brain.toml] [--scan MR.nii.gz ...] [--out DIR]``.

A legible plate has contrast and dark lines: over the pixels the scan covers (alpha above 1/255), the
picture composited on white, its luminance (Rec. 709, of the 8-bit sRGB values, 0..1) has a standard
deviation of at least 0.12 and a 5th percentile of at most 0.55 (a skull-stripped brain with
``mri_brain_gyri``: 0.160 and 0.39; the CT head with ``ct_head_skull``: 0.168 and 0.41). Renders each scan
(DRAFT, the look's view) and prints both figures and whether they meet the targets; ``--out`` keeps the
PNGs. Nothing is asserted (a benchmark; ``tests/blender/look/test_brain_look.py`` checks a small render).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

STD_MIN, P5_MAX = 0.12, 0.55


def legibility(rgba: np.ndarray) -> tuple[float, float]:
    """(luminance std, 5th percentile) over the covered pixels of an 8-bit RGBA picture, composited on white."""
    rgba = rgba.astype(np.float64) / 255.0
    alpha = rgba[..., 3:4]
    on_white = rgba[..., :3] * alpha + (1.0 - alpha)
    lum = on_white @ np.array([0.2126, 0.7152, 0.0722])
    covered = lum[rgba[..., 3] > 1.0 / 255.0]
    if not covered.size:
        return 0.0, 1.0
    return float(covered.std()), float(np.percentile(covered, 5))


def render_look(look_path: str, scan: str, size: int, engine: str, out_png: str, cache_dir: str | None) -> tuple:
    """Render ``scan`` with the look file (DRAFT, transparent) to ``out_png``: (seconds, the import's notes)."""
    import bpy
    from PIL import Image

    from npr_anatomy_addon import api

    bpy.ops.wm.read_factory_settings(use_empty=True)
    ill = api.load_look(look_path)
    ill.look.render.engine, ill.look.render.quality = engine, "DRAFT"
    ill.output.size, ill.output.background = [size, size], "TRANSPARENT"
    warnings: list = []
    t = time.perf_counter()
    obj = api.import_scan(scan, look=ill.look, cache_dir=cache_dir, warnings=warnings, validated=True)
    api.render(obj, out_png, ill)
    return time.perf_counter() - t, warnings, np.asarray(Image.open(out_png).convert("RGBA"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=384)
    ap.add_argument("--engine", choices=("CYCLES", "EEVEE"), default="CYCLES")
    ap.add_argument("--look", default=os.path.join(ROOT, "sample_configs", "mri_head_brain.toml"))
    ap.add_argument(
        "--scan", nargs="+", default=[os.path.join(os.path.dirname(ROOT), "shared", "data", "mri_head", "MR.nii.gz")]
    )
    ap.add_argument("--out", default="", help="keep the PNGs in this folder")
    ap.add_argument("--cache-dir", default=None)
    args = ap.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix="brain-look-")
    os.makedirs(out, exist_ok=True)
    print(
        f"{os.path.basename(args.look)} at {args.size}x{args.size}, DRAFT, {args.engine}; targets: std >= "
        f"{STD_MIN}, 5th percentile <= {P5_MAX}"
    )
    for scan in args.scan:
        stem = os.path.basename(scan.rstrip("/")).split(".")[0]
        png = os.path.join(out, f"{stem}-{args.engine.lower()}-{args.size}.png")
        seconds, notes, rgba = render_look(args.look, scan, args.size, args.engine, png, args.cache_dir)
        std, p5 = legibility(rgba)
        ok = "ok" if std >= STD_MIN and p5 <= P5_MAX else "PALE"
        print(f"{stem}: luminance std {std:.3f}, 5th percentile {p5:.2f}: {ok} ({seconds:.0f} s, {png})", flush=True)
        for note in notes:
            print(f"  note: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
