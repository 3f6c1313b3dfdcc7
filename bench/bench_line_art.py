# SPDX-License-Identifier: GPL-3.0-or-later
"""Line-art benchmark: ``python bench/bench_line_art.py [--scan head|abdomen] [--size 512] [--quality FINAL]
[--repeat 2] [--count-size 1024]``.

Renders the bundled CThead with the default look (``--scan abdomen``: the shared abdomen CT with its
segmentation and ``sample_configs/ct_labels_liver_focus.toml``, labelled from its label map),
interleaved in one process: without anything, with the SVG (the levels' coverage and line images,
three to a render at 1/8 of the quality's samples, at least its ``line_art.MIN_SAMPLES``: one render
for the head's look, three for the abdomen's; the strokes, the writing), with the labels alone (their
coverage renders at as many samples and half the size, the anchors, the layout, the drawing into the
PNG) and with both; prints the medians and the ratios to the render (targets: the SVG at most 1.25x,
the labels at most 0.1x more than the render), in wall time and in CPU time (user and system, the
process and its children), and the load average. Then, at ``--count-size`` (DRAFT: the
counts hardly depend on the samples), the SVG's path and curve-node counts per layer and its strokes
(target: under 2,000 paths at 1024²), and writes ``--keep`` (the PNG and the SVG) when asked.
"""

from __future__ import annotations

import argparse
import copy
import os
import resource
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
    ap.add_argument("--scan", choices=("head", "abdomen"), default="head")
    ap.add_argument("--shared", default=os.path.join(os.path.dirname(ROOT), "shared", "data"))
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


def cpu_time() -> float:
    """User and system CPU seconds of this process (all its threads) and its children."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _scene(args):
    """(scan path, its look, the scan object) of ``args.scan``, in a fresh file."""
    import bpy

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.samples import SAMPLES
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline

    if args.scan == "head":
        s = SAMPLES["CT_HEAD"]
        path, labels, look, modality = s.path, "", Look(), s.modality
    else:
        path = os.path.join(args.shared, "ct_abdomen", "example_ct.nii.gz")
        labels = os.path.join(args.shared, "ct_abdomen", "example_seg.nii.gz")
        look, modality = (
            config.load(os.path.join(ROOT, "sample_configs", "ct_labels_liver_focus.toml"), need_scan=False).look,
            "CT",
        )
    bpy.ops.wm.read_factory_settings(use_empty=True)
    look = look.validate()
    prepared = pipeline.prepare_volume(path, ImportSettings(modality=modality), labels=labels)
    return path, look, scan_object.create_scan_object(prepared, look=look)


def _report(args, times: dict, cpu: dict) -> None:
    """The medians and their ratios to the render, in wall and CPU time, and each round's ratios (the
    kinds ran one after another: a round's ratios share the machine's load)."""
    print(f"load average (1, 5, 15 min) at the end: {', '.join(f'{v:.1f}' for v in os.getloadavg())}")
    for what, table in (("wall", times), ("CPU", cpu)):
        med = {k: sorted(v)[len(v) // 2] for k, v in table.items()}
        a = med["render"]
        print(
            f"{args.scan} {args.size}², {args.quality}, median of {args.repeat} (interleaved), {what} time: render "
            f"{a:.2f} s, with SVG {med['svg']:.2f} s ({med['svg'] / a:.2f}x, target <= 1.25x), with labels "
            f"{med['labels']:.2f} s ({med['labels'] / a - 1:+.3f}x, target <= +0.1x), with both "
            f"{med['svg+labels']:.2f} s (the labels {(med['svg+labels'] - med['svg']) / a:+.3f}x over the SVG)"
        )
        rounds = [
            f"{s / r:.2f}x, {lab / r - 1:+.3f}x" for r, s, lab in zip(table["render"], table["svg"], table["labels"])
        ]
        print(f"  {what}, each round (SVG, labels): {'; '.join(rounds)}")


def main():
    args = _args()
    import bpy

    from npr_anatomy_addon.look.illustration import Illustration, Labels, Output
    from npr_anatomy_addon.outputs import line_art
    from npr_anatomy_addon.render import engine as render_mod
    from npr_anatomy_addon.scene import camera as camera_mod

    scan, base, obj = _scene(args)
    sc = bpy.context.scene
    tmp = tempfile.mkdtemp(prefix="npr-bench-svg-")

    def run(size, quality, svg, labels=False):
        look = copy.deepcopy(base)
        look.render.quality = quality
        out = Output(size=[size, size], svg=svg, labels=Labels(enabled=labels))
        ill = Illustration(scan, look=look.validate(), output=out)
        sc.render.resolution_x = sc.render.resolution_y = size
        camera_mod.frame_camera(sc, obj, "ANTERIOR")
        render_mod.configure_render(sc, obj, quality, "CYCLES", ill.look)
        png = os.path.join(tmp, "head.png")
        t, c = time.perf_counter(), cpu_time()
        render_mod.render_to_file(sc, png)
        path = None
        if svg or labels:
            path = line_art.export_svg(sc, obj, ill, os.path.join(tmp, "head.svg") if svg else None, png)
        return time.perf_counter() - t, path, cpu_time() - c

    run(64, args.quality, True, True)  # shader compilation, untimed
    kinds = {"render": (False, False), "svg": (True, False), "labels": (False, True), "svg+labels": (True, True)}
    times = {k: [] for k in kinds}
    cpu = {k: [] for k in kinds}
    for _ in range(args.repeat):
        for k, (svg, labels) in kinds.items():
            wall, _, used = run(args.size, args.quality, svg, labels)
            times[k].append(wall)
            cpu[k].append(used)
    _report(args, times, cpu)
    _, svg, _ = run(args.count_size, "DRAFT", True)
    for label, (n, nodes) in counts(svg).items():
        print(f"  {args.count_size}² layer {label}: {n} paths, {nodes} curve nodes")
    for g in ET.parse(svg).getroot().iter(SVG + "g"):
        if (g.get("id") or "").endswith("-lines"):
            n = len(g.findall(f".//{SVG}path"))
            widths = sorted(float(p.get("stroke-width")) for p in g.iter(SVG + "path"))
            print(f"  {args.count_size}² {g.get('id')}: {n} strokes, median width {widths[len(widths) // 2]:.2f} px")
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
        for name in ("head.png", "head.svg"):
            shutil.copy(os.path.join(tmp, name), os.path.join(args.keep, name))
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
