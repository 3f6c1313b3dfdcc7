# SPDX-License-Identifier: GPL-3.0-or-later
"""Label-level benchmark: ``python bench/bench_labels.py [--runs 3] [--size 192]``.

On ``ct_abdomen`` with its 41-structure segmentation (origin put right, as in tests/test_label_levels.py):
- render: a label look (liver in its own colour, vertebrae hatched, bone, skin) against the same look by
  density ranges (the same four levels and styles, thresholds instead of labels), Cycles DRAFT, same
  size and camera, runs interleaved in one process; prints the median ratio label / density;
- import: ``prepare_volume`` with and without the label map (no cache), interleaved; prints the ratio,
  and the one-off writing of the derived .vdb with the look's label grids.
Targets (issue 14): render ratio <= 1.3; the label map adds <= 50% to the import.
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
    from test_label_levels import CT, fixed_seg, label_look

    from npr_anatomy_addon import camera, label_grids, pipeline, render, scan_object
    from npr_anatomy_addon.import_settings import ImportSettings
    from npr_anatomy_addon.look import Look

    tmp = Path(tempfile.mkdtemp(prefix="bench-labels-"))
    seg = fixed_seg(tmp)
    imports = {"scan": [], "scan + labels": []}
    for k in range(args.runs):
        for name, labels in (("scan", ""), ("scan + labels", seg)):
            t = time.perf_counter()
            pv = pipeline.prepare_volume(CT, ImportSettings(), tmp / f"c{k}{len(labels)}", use_cache=False,
                                         labels=labels)
            imports[name].append(time.perf_counter() - t)
    by_label = label_look().validate()
    t = time.perf_counter()
    label_grids.with_label_grids(pv.vdb_path, label_grids.slots(by_label, pv.meta), pv.meta)
    derived = time.perf_counter() - t
    by_density = Look.from_dict({"levels": [
        {"name": "liver", "min_density": 0.52, **{k: v for k, v in by_label.levels[0].to_dict().items()
                                                   if k not in ("name", "labels", "min_density")}},
        {"name": "vertebrae", "min_density": 0.49, **{k: v for k, v in by_label.levels[1].to_dict().items()
                                                       if k not in ("name", "labels", "density_from", "min_density")}},
    ], "transfer_function": {"skin": {"opacity": 0.02}}}).validate()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    obj = scan_object.create_scan_object(pv, look=by_label)
    scene.render.resolution_x = scene.render.resolution_y = args.size
    camera.frame_camera(scene, obj, "ANTERIOR")
    times = {"labels": [], "density": []}
    for k in range(args.runs + 1):
        for name, look in (("labels", by_label), ("density", by_density)):
            scan_object.apply_look(obj, look)
            render.configure_render(scene, obj, "DRAFT", "CYCLES", look)
            t = time.perf_counter()
            render.render_to_file(scene, str(tmp / f"{name}.png"))
            if k:   # the first round warms up (kernel, grids)
                times[name].append(time.perf_counter() - t)
    med = {k: statistics.median(v) for k, v in times.items()}
    imp = {k: statistics.median(v) for k, v in imports.items()}
    print(f"render {args.size}^2 Cycles DRAFT, median of {args.runs} interleaved: label look {med['labels']:.2f} s, "
          f"density look {med['density']:.2f} s, ratio {med['labels'] / med['density']:.2f} (target <= 1.3)")
    print(f"import, median of {args.runs} interleaved: scan {imp['scan']:.2f} s, with the label map "
          f"{imp['scan + labels']:.2f} s, +{100 * (imp['scan + labels'] / imp['scan'] - 1):.0f}% (target <= 50%); "
          f"the look's label grids (derived .vdb, once per look): {derived:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
