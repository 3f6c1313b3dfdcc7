# SPDX-License-Identifier: GPL-3.0-or-later
"""Legibility of the looks at print size: ``python bench/bench_legibility.py [--size 1024] [--quality FINAL]
[--modalities]``.

What an illustration needs to read in print: contour lines at least 1.5 px wide and at
least 3x darker than the surface beside them, toon bands at least 10 L* apart. Measured on renders
of the bundled CT head (focus level only, from the EXR focus layer):

- toon: the L* (CIE 1976) of the focus level's opaque pixels, clustered into as many groups as the
  look has tones (1-D k-means); the smallest gap between neighbouring groups;
- contours: the same look with contours on and off; contour pixels are where the line darkens the
  surface by more than 20%; their width = 2 x area / perimeter (a thin line's perimeter is twice its
  length), their darkness = luminance without / with the line (linear).
With ``--modalities`` the same figures for every look made for a kind of scan, on its real scan (the
modality gallery's, ``look.gallery_looks.MODALITY_PANELS``, from ``--shared-data``): the contours of its focus
level where it has them, its toon bands where the focus level is toon-shaded.
Prints the figures and whether each meets its target; nothing is asserted (a benchmark).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def lightness(rgb: np.ndarray) -> np.ndarray:
    """CIE L* of scene-linear Rec.709 colours."""
    y = rgb @ np.array([0.2126, 0.7152, 0.0722])
    return np.where(y > 0.008856, 116.0 * np.cbrt(y) - 16.0, 903.3 * y)


def toon_gap(layers: dict, tones: int) -> float:
    """The smallest L* gap between neighbouring tone groups of the focus level's opaque pixels."""
    alpha = layers["focus"][..., 3]
    rgb = layers["focus"][..., :3][alpha > 0.95] / alpha[alpha > 0.95, None]
    lum = np.sort(lightness(rgb))
    centres = np.quantile(lum, (np.arange(tones) + 0.5) / tones)
    for _ in range(50):  # 1-D k-means
        groups = np.argmin(np.abs(lum[:, None] - centres[None, :]), axis=1)
        centres = np.array([lum[groups == k].mean() if (groups == k).any() else centres[k] for k in range(tones)])
    return float(np.diff(np.sort(centres)).min())


def contour_figures(with_lines: dict, without: dict) -> tuple[float, float]:
    """(width px, darkness ratio) of the focus level's contour lines."""
    a, b = with_lines["focus"], without["focus"]
    y_with = a[..., :3] @ np.array([0.2126, 0.7152, 0.0722])
    y_without = b[..., :3] @ np.array([0.2126, 0.7152, 0.0722])
    line = (b[..., 3] > 0.5) & (y_with < 0.8 * y_without)
    if not line.any():
        return 0.0, 1.0
    inside = line.copy()
    for axis in (0, 1):
        for shift in (-1, 1):
            inside &= np.roll(line, shift, axis=axis)
    perimeter = np.count_nonzero(line & ~inside)
    width = 2.0 * np.count_nonzero(line) / max(perimeter, 1)
    darkness = float(np.median(y_without[line]) / max(np.median(y_with[line]), 1e-6))
    return float(width), darkness


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--quality", choices=("DRAFT", "FINAL"), default="FINAL")
    ap.add_argument("--sample", default="CT_HEAD")
    ap.add_argument("--modalities", action="store_true", help="the looks per kind of scan, on their scans")
    ap.add_argument("--shared-data", default=os.path.join(os.path.dirname(ROOT), "shared", "data"))
    ap.add_argument(
        "--only",
        default="",
        help="with --modalities: the captions that start with one of these (comma-separated), e.g. 'MRI T1,CT abdomen'",
    )
    args = ap.parse_args(argv)
    if args.modalities:
        return modalities(args)

    import bpy

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.samples import SAMPLES
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.illustration import Illustration
    from npr_anatomy_addon.outputs import exr_layers
    from npr_anatomy_addon.render import engine as render
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline

    s = SAMPLES[args.sample]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    obj = scan_object.create_scan_object(pipeline.prepare_volume(s.path, ImportSettings(modality=s.modality)))

    def layers(look):
        look.render.quality = args.quality
        ill = Illustration(s.path, look=look)
        ill.output.size = [args.size, args.size]
        scan_object.apply_look(obj, look)
        render.setup_illustration(sc, obj, ill)
        return exr_layers.render_layers(sc, obj, modes=("focus",))

    looks = os.path.join(ROOT, "sample_configs")
    print(f"{args.sample} at {args.size}x{args.size}, {args.quality}")
    toon = config.load(os.path.join(looks, "toon_bone.toml"), need_scan=False).look
    n = len(toon.levels[0].toon.tones)
    gap = toon_gap(layers(toon), n)
    print(f"toon_bone: {n} tones, smallest gap {gap:.1f} L* (target >= 10): {'ok' if gap >= 10 else 'FAINT'}")
    _report(
        "focus_context_skull",
        config.load(os.path.join(looks, "focus_context_skull.toml"), need_scan=False).look,
        layers,
    )
    return 0


def _report(name: str, look, layers) -> None:
    """Contour and toon figures of ``look``'s focus level (``layers(look)``: its EXR layers)."""
    focus = look.levels[0]
    if focus.contours.enabled:
        plain = look.copy()
        plain.levels[0].contours.enabled = False
        width, darkness = contour_figures(layers(look), layers(plain))
        ok = width >= 1.5 and darkness >= 3.0
        print(
            f"{name}: contours {width:.2f} px wide (>= 1.5), {darkness:.2f}x darker (>= 3): {'ok' if ok else 'FAINT'}",
            flush=True,
        )
    if focus.shading == "TOON":
        gap = toon_gap(layers(look), len(focus.toon.tones))
        print(
            f"{name}: toon bands of the focus, smallest gap {gap:.1f} L* (>= 10): {'ok' if gap >= 10 else 'FAINT'}",
            flush=True,
        )


def modalities(args) -> int:
    import bpy

    from npr_anatomy_addon.look import gallery_looks
    from npr_anatomy_addon.look.illustration import Illustration
    from npr_anatomy_addon.outputs import exr_layers
    from npr_anatomy_addon.render import engine as render
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline

    print(f"looks per kind of scan at {args.size}x{args.size}, {args.quality}")
    only = tuple(w for w in args.only.split(",") if w)
    for caption, scan, settings, look, camera in gallery_looks.modality_items(args.shared_data):
        if only and not caption.startswith(only):
            continue
        bpy.ops.wm.read_factory_settings(use_empty=True)
        sc = bpy.context.scene
        obj = scan_object.create_scan_object(pipeline.prepare_volume(scan, settings), sc.collection, look=look)

        def layers(lk, obj=obj, sc=sc, scan=scan, settings=settings, camera=camera):
            lk.render.quality = args.quality
            ill = Illustration(scan, settings, lk, camera)
            ill.output.size = [args.size, args.size]
            scan_object.apply_look(obj, lk)
            render.setup_illustration(sc, obj, ill)
            return exr_layers.render_layers(sc, obj, modes=("focus",))

        _report(caption, look, layers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
