# SPDX-License-Identifier: GPL-3.0-or-later
"""Side-panel responsiveness: Python time per slider update and per style switch.

    .venv/bin/python bench/bench_panel.py [--updates 1000]

A "slider update" sets one panel property through Blender's RNA (as dragging a slider does), which
runs the update callback that applies the look to the material (node values only). A "ramp drag"
moves a point of the transfer function widget and times the handler that maps it back onto the look
(``tf_widget.sync``: read the ramp, map the edit, write the peak, apply); "shift slider" moves the
whole transfer function. A "style switch"
changes a level's shading, which rebuilds that level's node group. Targets: median
<= 2 ms per slider update, <= 50 ms per style switch. Prints medians, 95th percentiles and the ratio
to each target (below 1.0 = within target).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
os.environ.setdefault("XDG_CACHE_HOME", tempfile.mkdtemp(prefix="npr-bench-"))

import bpy

import npr_anatomy_addon
from npr_anatomy_addon.look.levels import SHADING_STYLES


def sliders(obj):
    """(property group, name, values) for the sliders a user drags most."""
    p = obj.npr_anatomy.look
    tf, bone, skin = p.transfer_function, p.levels[0], p.levels[1]
    return [
        (tf.skin, "opacity", [0.02, 0.05, 0.1, 0.2]),
        (tf.bone, "opacity", [0.5, 0.7, 0.9]),
        (tf.bone, "center", [0.7, 0.74, 0.78]),
        (bone.contours, "threshold", [0.2, 0.3, 0.4]),
        (bone.contours, "color", [(0.1, 0.0, 0.0), (0.0, 0.0, 0.1)]),
        (bone.phong, "diffuse", [0.6, 0.8, 1.0]),
        (bone, "min_density", [0.45, 0.46, 0.47]),
        (skin.abstraction, "saturation_factor", [1.5, 2.0, 3.0]),
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--updates", type=int, default=1000)
    ap.add_argument("--switches", type=int, default=1000)
    args = ap.parse_args(argv)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    npr_anatomy_addon.register()
    try:
        assert bpy.ops.npr_anatomy.add_sample(sample="CT_HEAD") == {"FINISHED"}
        obj = bpy.context.active_object
        items = sliders(obj)
        times = []
        for i in range(args.updates):
            pg, name, values = items[i % len(items)]
            value = values[(i // len(items)) % len(values)]
            t = time.perf_counter()
            setattr(pg, name, value)
            times.append(time.perf_counter() - t)
        # the transfer function widget: drag the bone plateau's lower edge back and forth (Blender
        # updates the material, the handler maps the edit back onto the look: tf_widget.sync)
        from npr_anatomy_addon.ui import tf_widget

        drags, shifts = [], []
        ramp = tf_widget.handle.NprMaterial(obj.data.materials[0]).transfer_function
        from npr_anatomy_addon.look import transfer_edit as tf_edit
        from npr_anatomy_addon.scene import scan_object
        from npr_anatomy_addon.ui import props

        for i in range(args.updates // 4):
            shown, _ = tf_edit.drawn(props.read_look(obj), scan_object.scan_meta(obj))
            edge = shown.bone.center - shown.bone.width / 2  # the bone plateau's lower edge
            k = min(range(len(ramp.elements)), key=lambda j: abs(ramp.elements[j].position - edge))
            ramp.elements[k].position += 0.0004 if (i // 50) % 2 == 0 else -0.0004  # a slow drag: new values
            t = time.perf_counter()
            tf_widget.sync(obj)
            drags.append(time.perf_counter() - t)
        tf = obj.npr_anatomy.look.transfer_function
        for i in range(args.updates // 4):
            t = time.perf_counter()
            tf.shift = (i - args.updates // 8) * 0.0004  # every value new, as in a real drag
            shifts.append(time.perf_counter() - t)
        tf.shift = 0.0
        bone = obj.npr_anatomy.look.levels[0]
        switches = []
        styles = [s for s in SHADING_STYLES if s != bone.shading] + [bone.shading]
        for i in range(args.switches):
            t = time.perf_counter()
            bone.shading = styles[i % len(styles)]
            switches.append(time.perf_counter() - t)
    finally:
        npr_anatomy_addon.unregister()

    def report(label, xs, target_ms):
        xs = sorted(x * 1e3 for x in xs)
        med, p95 = statistics.median(xs), xs[int(0.95 * (len(xs) - 1))]
        print(
            f"{label:<16} n={len(xs):5d}  median {med:7.3f} ms  p95 {p95:7.3f} ms  "
            f"target {target_ms:g} ms  ratio {med / target_ms:.2f}"
        )

    print("NPR Anatomy panel benchmark (CT head 256x256x113, Python time per property set)")
    report("slider update", times, 2.0)
    report("ramp drag", drags, 2.0)
    report("shift slider", shifts, 2.0)
    report("style switch", switches, 50.0)


if __name__ == "__main__":
    main()
