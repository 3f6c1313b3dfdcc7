# SPDX-License-Identifier: GPL-3.0-or-later
"""Label-level benchmark: ``python bench/bench_labels.py [--runs 3] [--size 192]``.

On ``ct_abdomen`` with its 41-structure segmentation (read as it is: its header places it over the CT's slices 82-111):
- render: a label look (liver, vertebrae hatched, bone, skin) against the same look by density ranges
  (the same four levels, styles and transfer function, thresholds instead of labels), Cycles DRAFT,
  same size and camera, runs interleaved in one process; prints the median ratio label / density, and
  the same with the liver in its own opaque colour (then the label look draws more than the other);
- import: ``prepare_volume`` with and without the label map (no cache), interleaved; prints the ratio,
  and the one-off writing of the derived .vdb with the look's label grids.
Targets: render ratio <= 1.3; the label map adds <= 50% to the import.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", type=int, default=192)
    args = ap.parse_args()
    import bpy
    from test_label_levels import CT, SEG, label_look

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.render import engine as render
    from npr_anatomy_addon.scene import camera, scan_object
    from npr_anatomy_addon.volume import label_grids, pipeline

    tmp = Path(tempfile.mkdtemp(prefix="bench-labels-"))
    seg = SEG
    imports = {"scan": [], "scan + labels": []}
    for k in range(args.runs):
        for name, labels in (("scan", ""), ("scan + labels", seg)):
            t = time.perf_counter()
            pv = pipeline.prepare_volume(
                CT, ImportSettings(), tmp / f"c{k}{len(labels)}", use_cache=False, labels=labels
            )
            imports[name].append(time.perf_counter() - t)
    # the label look draws the liver in the transfer function's colours and opacity, as the density look
    # draws its levels: the same opacity along every ray, so the ratio is the cost of the labels
    by_label = label_look().validate()
    by_label.levels[0].own_colour = False
    t = time.perf_counter()
    label_grids.write_derived_grids(pv.vdb_path, label_grids.slots(by_label, pv.meta), pv.meta)
    derived = time.perf_counter() - t
    own = label_look().validate()

    def as_density(look, thresholds):
        levels = []
        for lv, at in zip(look.levels, thresholds):
            d = {k: v for k, v in lv.to_dict().items() if k not in ("labels", "density_from", "min_density")}
            levels.append(dict(d, min_density=at))
        return Look.from_dict({"levels": levels, "transfer_function": {"skin": {"opacity": 0.02}}}).validate()

    by_density = as_density(by_label, (0.52, 0.49))
    own_density = as_density(own, (0.52, 0.49))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    obj = scan_object.create_scan_object(pv, look=by_label)
    scene.render.resolution_x = scene.render.resolution_y = args.size
    camera.frame_camera(scene, obj, "ANTERIOR")
    times = {"labels": [], "density": [], "labels, own colour": [], "density, own colour": []}
    for k in range(args.runs + 1):
        for name, look in (
            ("labels", by_label),
            ("density", by_density),
            ("labels, own colour", own),
            ("density, own colour", own_density),
        ):
            scan_object.apply_look(obj, look)
            render.configure_render(scene, obj, "DRAFT", "CYCLES", look)
            t = time.perf_counter()
            render.render_to_file(scene, str(tmp / f"{name.replace(', ', '-').replace(' ', '_')}.png"))
            if k:  # the first round warms up (kernel, grids)
                times[name].append(time.perf_counter() - t)
    med = {k: statistics.median(v) for k, v in times.items()}
    imp = {k: statistics.median(v) for k, v in imports.items()}
    print(
        f"render {args.size}^2 Cycles DRAFT, median of {args.runs} interleaved: label look {med['labels']:.2f} s, "
        f"the same by density ranges {med['density']:.2f} s, ratio {med['labels'] / med['density']:.2f} "
        "(target <= 1.3)"
    )
    print(
        f"  with the liver in its own opaque colour: {med['labels, own colour']:.2f} s vs "
        f"{med['density, own colour']:.2f} s, ratio {med['labels, own colour'] / med['density, own colour']:.2f} "
        "(the label look then draws more: an opaque liver)"
    )
    print(f"  images in {tmp}")
    print(
        f"import, median of {args.runs} interleaved: scan {imp['scan']:.2f} s, with the label map "
        f"{imp['scan + labels']:.2f} s, +{100 * (imp['scan + labels'] / imp['scan'] - 1):.0f}% (target <= 50%); "
        f"the look's label grids (derived .vdb, once per look): {derived:.2f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
