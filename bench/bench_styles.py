# SPDX-License-Identifier: GPL-3.0-or-later
"""Style benchmark: ``python bench/bench_styles.py [--size 512] [--quality FINAL] [--engines CYCLES,EEVEE]``.

Renders the bundled CThead with each shading style on the bone level (default look otherwise), then
the default look with the depth cueing part, with boundary + silhouette enhancement (on the bone, and on
both levels), with contours of a width in pixels and with a three-sphere lit-sphere style transfer
function on the bone, and with the plain transfer-function DVR material
(shader_nodes.dvr), same scene and render settings (the quality's samples and steps, without
denoising, whose fixed cost per image would dilute the ratio), in one process; each case is rendered
once untimed (shader compilation), then ``--repeat`` times.
Prints the median seconds and the median of the rounds' ratios style / plain DVR (each round renders
the two side by side) per engine, of the wall time and of the process's CPU time (all render threads;
steadier on a shared machine). Target: every style <= 1.3x.
EEVEE here runs on the CPU through Mesa (llvmpipe): its times are not GPU times.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def _args():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--quality", choices=("PREVIEW", "DRAFT", "FINAL"), default="FINAL")
    ap.add_argument("--engines", default="CYCLES,EEVEE")
    ap.add_argument("--sample", default="CT_HEAD")
    ap.add_argument("--repeat", type=int, default=3, help="timed renders per case (the median is shown)")
    ap.add_argument("--styles", default=None, help="comma-separated subset of the shading styles")
    ap.add_argument("--no-parts", action="store_true", help="only the shading styles, not the level parts")
    ap.add_argument("--parts", default=None, help="comma-separated subset of the level parts (e.g. '+px lines')")
    return ap.parse_args()


class Bench:
    """The sample scan with its NPR material and a plain DVR material, rendered alternately."""

    def __init__(self, args):
        import bpy

        from npr_anatomy_addon.io.import_settings import ImportSettings
        from npr_anatomy_addon.io.samples import SAMPLES
        from npr_anatomy_addon.look.model import Look
        from npr_anatomy_addon.scene import camera as camera_mod
        from npr_anatomy_addon.scene import scan_object
        from npr_anatomy_addon.volume import pipeline
        from shader_nodes import dvr

        self.args = args
        s = SAMPLES[args.sample]
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.sc = sc = bpy.context.scene
        prepared = pipeline.prepare_volume(s.path, ImportSettings(modality=s.modality))
        self.obj = scan_object.create_scan_object(prepared)
        sc.render.resolution_x = sc.render.resolution_y = args.size
        camera_mod.frame_camera(sc, self.obj, "ANTERIOR")
        self.npr_mat = self.obj.data.materials[0]
        tf = Look().transfer_function
        self.dvr_mat = dvr.build_dvr_material(
            "plain DVR", tf.points(), tf.opacity_scale, scan_object.scan_meta(self.obj)["scale"]
        )
        self.out = os.path.join(tempfile.mkdtemp(prefix="npr-bench-"), "frame.png")

    def setup(self, engine, look, material, apply=True):
        from npr_anatomy_addon.render import engine as render_mod
        from npr_anatomy_addon.scene import compositor, scan_object

        self.obj.data.materials[0] = material
        if apply:
            scan_object.apply_look(self.obj, look)
        # the same render settings for both (e.g. EEVEE's 1-2 px froxels when the look hatches), and
        # no denoising: its fixed cost per image would dilute the shading's ratio
        render_mod.configure_render(self.sc, self.obj, self.args.quality, engine, look)
        render_mod.set_denoising(self.sc, "")
        compositor.setup_post(self.sc, None)

    def once(self):
        """(wall, CPU) seconds of one render: the process's CPU time (every render thread's) is the
        work done, which a busy shared machine does not inflate as it does the wall time."""
        from npr_anatomy_addon.render import engine as render_mod

        t, c = time.perf_counter(), time.process_time()
        render_mod.render_to_file(self.sc, self.out)
        return time.perf_counter() - t, time.process_time() - c

    def compare(self, engine, look):
        """Median (wall, CPU) times of plain DVR and of ``look``, rendered alternately (the machine's
        drift hits both alike); each is rendered once untimed first (shader compilation)."""
        dvr_t, npr_t = [], []
        for i in range(self.args.repeat + 1):
            self.setup(engine, look, self.dvr_mat, apply=False)
            t = self.once()
            if i:
                dvr_t.append(t)
            self.setup(engine, look, self.npr_mat)
            t = self.once()
            if i:
                npr_t.append(t)

        def median(xs):
            return sorted(xs)[len(xs) // 2]

        # the ratio is the median of each round's own ratio (a render and the DVR render beside it), which
        # the machine's drift between rounds does not move as it moves the two medians of the times
        return tuple(
            (
                median([d[k] for d in dvr_t]),
                median([n[k] for n in npr_t]),
                median([n[k] / d[k] for d, n in zip(dvr_t, npr_t)]),
            )
            for k in (0, 1)
        )


def _part_looks(only: str | None = None) -> list:
    """(name, look): the default look with each new level part on the bone level (the focus, as the
    shading styles are measured), and enhancement on both levels too (the skin then reads normals and
    gradients it does not need otherwise); ``only``: the comma-separated names to keep."""
    from npr_anatomy_addon.look.model import Look

    cue, enhance, both, pixels, stf = Look(), Look(), Look(), Look(), Look()
    cue.levels[0].depth_cue.cue = cue.levels[0].depth_cue.shift = True
    enhance.levels[0].enhancement.boundary = enhance.levels[0].enhancement.silhouette = True
    for lv in both.levels:
        lv.enhancement.boundary = lv.enhancement.silhouette = True
    pixels.levels[0].contours.width_mode = "PIXELS"
    stf.levels[0].shading = "MATCAP"
    stf.levels[0].matcap.spheres = 3
    parts = [
        ("+depth cue", cue.validate()),
        ("+enhance", enhance.validate()),
        ("+enh. both", both.validate()),
        ("+px lines", pixels.validate()),
        ("matcap x3", stf.validate()),
    ]
    if only is None:
        return parts
    names = only.split(",")
    unknown = set(names) - {name for name, _ in parts}
    if unknown:
        raise SystemExit(f"--parts: no part {sorted(unknown)}; the parts are {[name for name, _ in parts]}")
    return [(name, look) for name, look in parts if name in names]


def main():
    args = _args()
    from npr_anatomy_addon.look.levels import SHADING_STYLES

    bench = Bench(args)
    print(f"{args.sample} at {args.size}x{args.size}, quality {args.quality}, median of {args.repeat}")
    print(
        f"{'engine':7} {'style':10} {'DVR s':>7} {'style s':>8} {'ratio':>6}   {'DVR cpu':>8} {'style cpu':>9} "
        f"{'ratio':>6}"
    )
    cases = [(style, _styled(style)) for style in (args.styles.split(",") if args.styles else SHADING_STYLES)]
    for engine in args.engines.split(","):
        for name, look in cases + ([] if args.no_parts else _part_looks(args.parts)):
            (base, t, ratio), (base_cpu, t_cpu, ratio_cpu) = bench.compare(engine, look)
            print(
                f"{engine:7} {name:10} {base:7.2f} {t:8.2f} {ratio:5.2f}x   {base_cpu:8.2f} {t_cpu:9.2f} "
                f"{ratio_cpu:5.2f}x",
                flush=True,
            )


def _styled(style):
    from npr_anatomy_addon.look.model import Look

    look = Look()
    look.levels[0].shading = style
    return look.validate()


if __name__ == "__main__":
    main()
