# SPDX-License-Identifier: GPL-3.0-or-later
"""Render-time cost of the image-space (compositor) stack, relative to the same render without it.

    .venv/bin/python bench/bench_post.py [--size 1024] [--quality DRAFT] [--engine CYCLES] [--repeat 2]

CThead, default look, same scene and settings; each stack is rendered alternately with the plain
render (so the machine's drift hits both alike); the ratio of medians is printed (target <= 1.5x at
1024x1024). Stacks: Kuwahara on the whole image (no auxiliary layer), Kuwahara on the context plus
Sobel outlines of the focus mask (one auxiliary layer), difference-of-Gaussians lines on the depth
image (one auxiliary layer), anisotropic Kuwahara and bilateral blur.
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
os.environ.setdefault("XDG_CACHE_HOME", tempfile.mkdtemp(prefix="npr-bench-"))

import bpy

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.io.samples import SAMPLES
from npr_anatomy_addon.look import illustration
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume import pipeline


def stacks():
    def make(**parts):
        def apply(post):
            for part, values in parts.items():
                for k, v in values.items():
                    setattr(getattr(post, part), k, v)

        return apply

    return {
        "kuwahara (all)": make(abstraction={"method": "KUWAHARA", "where": "ALL", "size": 6}),
        "kuwahara ctx + sobel focus": make(
            abstraction={"method": "KUWAHARA", "where": "CONTEXT", "size": 6},
            edges={"method": "SOBEL", "source": "FOCUS_MASK", "threshold": 0.2},
        ),
        "DoG on depth": make(edges={"method": "DOG", "source": "DEPTH", "width": 1.5, "threshold": 0.1}),
        "anisotropic kuwahara": make(abstraction={"method": "ANISOTROPIC_KUWAHARA", "where": "ALL", "size": 6}),
        "bilateral (all)": make(abstraction={"method": "BILATERAL", "where": "ALL", "size": 6}),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--quality", default="DRAFT", choices=("DRAFT", "FINAL"))
    ap.add_argument("--engine", default="CYCLES", choices=("CYCLES", "EEVEE"))
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--stacks", default=None, help="comma-separated subset of the stacks' names")
    args = ap.parse_args(argv)
    chosen = stacks()
    if args.stacks:
        names = args.stacks.split(",")
        if set(names) - set(chosen):
            raise SystemExit(f"--stacks: no stack {sorted(set(names) - set(chosen))}; the stacks are {list(chosen)}")
        chosen = {name: chosen[name] for name in names}

    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    s = SAMPLES["CT_HEAD"]
    prep = pipeline.prepare_volume(s.path, ImportSettings(modality=s.modality))
    obj = scan_object.create_scan_object(prep)
    base = illustration.Illustration(s.path)
    base.look.render.quality, base.look.render.engine = args.quality, args.engine
    base.output.size = [args.size, args.size]
    out = tempfile.mkdtemp(prefix="npr-bench-post-")

    def timed(ill):
        t = time.perf_counter()
        render_mod.render_illustration(sc, obj, ill, os.path.join(out, "img.png"))
        return time.perf_counter() - t

    timed(base)  # warm-up (loads grids, compiles kernels)
    print(
        f"image-space stack cost: CThead, {args.engine} {args.quality} {args.size}x{args.size}, median of {args.repeat}"
    )
    for name, apply in chosen.items():
        ill = copy.deepcopy(base)
        apply(ill.look.post)
        plain, post = [], []
        for _ in range(args.repeat):
            plain.append(timed(base))
            post.append(timed(ill))
        p, q = statistics.median(plain), statistics.median(post)
        print(f"  {name:<28} plain {p:6.2f} s  with stack {q:6.2f} s  ratio {q / p:.2f}  (target <= 1.5)", flush=True)


if __name__ == "__main__":
    main()
