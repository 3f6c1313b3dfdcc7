# SPDX-License-Identifier: GPL-3.0-or-later
"""Turntable benchmark: what a turntable's frames after the first cost.

    .venv/bin/python bench/bench_turntable.py [--size 256] [--frames 6] [--quality DRAFT] [--rounds 2]

Renders the bundled CT head's default look as a turntable of ``--frames`` frames through
``outputs.render_outputs`` (what the CLI, the panel and batches run): the look applied and the scene
set up once, later frames only moving the camera, with Cycles' persistent data on. For comparison,
the same frames each set up from scratch without persistent data (how turntables rendered before),
the two alternated ``--rounds`` times in one process. Prints the first frame's time, the mean of the
later frames and their ratio. Target: later frames <= 0.8x the first.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def _args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--quality", default="DRAFT")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--sample", default="CT_HEAD")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = _args(argv)
    import bpy

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.samples import SAMPLES
    from npr_anatomy_addon.look.illustration import Camera, Illustration
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.outputs import render_outputs as outputs
    from npr_anatomy_addon.render import engine as render_mod
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline

    s = SAMPLES[args.sample]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    settings = ImportSettings(modality=s.modality)
    obj = scan_object.create_scan_object(pipeline.prepare_volume(s.path, settings))
    look = Look()
    look.render.quality = args.quality
    ill = Illustration(s.path, settings, look.validate(), Camera())
    ill.output.size = [args.size, args.size]
    ill.output.turntable = args.frames
    ill.output.preview = False
    out = tempfile.mkdtemp(prefix="npr-bench-turntable-")
    frames = outputs.turntable_frames(ill)

    def reusing():
        times, last = [], time.perf_counter()

        def tick(done, total, path):
            nonlocal last
            now = time.perf_counter()
            times.append(now - last)
            last = now

        outputs.render_outputs(sc, obj, ill, os.path.join(out, "t.png"), progress=tick)
        return times

    def from_scratch():
        times = []
        for k, frame in enumerate(frames):
            t = time.perf_counter()
            with render_mod.alone(sc, obj):
                render_mod.render_illustration(sc, obj, frame, os.path.join(out, f"s_{k:04d}.png"))
            times.append(time.perf_counter() - t)
        return times

    print(
        f"{args.sample} at {args.size}x{args.size}, {args.quality}, {args.frames} frames, Cycles "
        f"(persistent data is {'on' if sc.render.use_persistent_data else 'off'} outside turntables)"
    )
    print(f"{'round':5} {'how':26} {'first s':>8} {'later s':>8} {'later/first':>11}")
    from_scratch()  # untimed: compiles the shaders, fills the caches
    for r in range(1, args.rounds + 1):
        for name, run in (("turntable (reuse)", reusing), ("each frame from scratch", from_scratch)):
            times = run()
            later = sum(times[1:]) / max(1, len(times) - 1)
            print(f"{r:5d} {name:26} {times[0]:8.2f} {later:8.2f} {later / times[0]:10.2f}x", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
