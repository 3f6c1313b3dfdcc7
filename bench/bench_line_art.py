# SPDX-License-Identifier: GPL-3.0-or-later
"""Line-art benchmark: ``python bench/bench_line_art.py [--size 512] [--quality FINAL] [--repeat 2]
[--count-size 1024]``.

Renders the bundled CThead with the default look, alternately without and with the SVG (the coverage
render at 1/8 of the samples, the tracing, the writing), in one process, and prints the medians and
their ratio (target: the SVG adds at most 25%). Then, at ``--count-size`` (DRAFT: the counts hardly
depend on the samples), the SVG's path and curve-node counts per layer (target: under 2,000 paths at
1024²), and writes ``--keep`` (the PNG and the SVG) when asked.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

SVG = "{http://www.w3.org/2000/svg}"
INK = "{http://www.inkscape.org/namespaces/inkscape}"


def _args():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--quality", choices=("DRAFT", "FINAL"), default="FINAL")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--count-size", type=int, default=1024)
    ap.add_argument("--keep", default=None, help="folder to keep the counted PNG and SVG in")
    return ap.parse_args()


def counts(svg: str) -> dict:
    """layer label -> (paths, curve nodes)."""
    out = {}
    for layer in ET.parse(svg).getroot().findall(SVG + "g"):
        paths = layer.findall(f".//{SVG}path")
        out[layer.get(INK + "label")] = (len(paths), sum(p.get("d").count(" C ") + 1 for p in paths))
    return out


def main():
    args = _args()
    import bpy

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.samples import SAMPLES
    from npr_anatomy_addon.look.illustration import Illustration, Output
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.outputs import line_art
    from npr_anatomy_addon.render import engine as render_mod
    from npr_anatomy_addon.scene import camera as camera_mod
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline

    s = SAMPLES["CT_HEAD"]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    obj = scan_object.create_scan_object(pipeline.prepare_volume(s.path, ImportSettings(modality=s.modality)))
    tmp = tempfile.mkdtemp(prefix="npr-bench-svg-")

    def run(size, quality, svg):
        look = Look()
        look.render.quality = quality
        ill = Illustration(s.path, look=look.validate(), output=Output(size=[size, size], svg=svg))
        sc.render.resolution_x = sc.render.resolution_y = size
        camera_mod.frame_camera(sc, obj, "ANTERIOR")
        render_mod.configure_render(sc, obj, quality, "CYCLES", ill.look)
        png = os.path.join(tmp, "head.png")
        t = time.perf_counter()
        render_mod.render_to_file(sc, png)
        path = line_art.export_svg(sc, obj, ill, os.path.join(tmp, "head.svg"), png) if svg else None
        return time.perf_counter() - t, path

    run(64, args.quality, True)   # shader compilation, untimed
    plain, with_svg = [], []
    for _ in range(args.repeat):
        plain.append(run(args.size, args.quality, False)[0])
        with_svg.append(run(args.size, args.quality, True)[0])
    a, b = sorted(plain)[len(plain) // 2], sorted(with_svg)[len(with_svg) // 2]
    print(f"CT_HEAD {args.size}², {args.quality}, median of {args.repeat}: render {a:.2f} s, with SVG {b:.2f} s, "
          f"ratio {b / a:.2f}x (target <= 1.25x)")
    _, svg = run(args.count_size, "DRAFT", True)
    for label, (n, nodes) in counts(svg).items():
        print(f"  {args.count_size}² layer {label}: {n} paths, {nodes} curve nodes")
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
        for name in ("head.png", "head.svg"):
            shutil.copy(os.path.join(tmp, name), os.path.join(args.keep, name))
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
