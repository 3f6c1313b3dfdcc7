# SPDX-License-Identifier: GPL-3.0-or-later
"""Work benchmark: what each style makes Cycles do per sample, counted instead of timed.

    .venv/bin/python bench/bench_work.py                         # every case of bench_styles, 64², DRAFT's step
    .venv/bin/python bench/bench_work.py --cases DVR,NONE,"+px lines" --size 48

The wall-clock ratios of ``bench_styles.py`` drift on a shared machine (docs/benchmarks.md, *Cost*: the same code
measured 1.24x and 1.50x for one case in two sessions). This renders each of its cases (the default
look with a style or a level part on the bone level, and the plain DVR material) once, on one thread,
at one sample, under valgrind's callgrind, counting inside Cycles' CPU path-tracing kernel only, and
prints figures that are the same on every run on the same kind of CPU:

- ``evals``: volume shader evaluations (ray-marching steps that reached the shader);
- per evaluation: grid reads (``float``: density; ``vec3``: the normal and curvature grids), image
  lookups (``img``: lit spheres, X-Toon, hatching textures), and instructions (``Ir``);
- ``Ir x``: the instructions against the plain DVR material's.

Instructions are not time: measured beside ``bench_styles.py`` on the development machine, a look's
wall ratio was about 1.16x its instruction ratio for every case (the shader interpreter's instructions
run slower than plain DVR's, mostly the integrator's arithmetic), a little more with the curvature
reads and the most with three lit spheres' image lookups (docs/benchmarks.md, *Cost*). The reads per evaluation
say what each case asks of the memory; how much they cost depends on the machine.

Needs valgrind (``apt install valgrind``); a case takes about a minute under it at 64². The function
names counted are those of Blender 5.0's Cycles CPU kernel (``svm_eval_nodes``, ``svm_node_attr``,
``kernel_tex_image_interp_trilinear_nanovdb<float3>``, ``svm_node_tex_image``); a newer Blender may
rename them, and then the script says which it did not find.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))

KERNEL = "*integrator_megakernel*"  # Cycles' CPU kernel (one per instruction set): counting starts inside it
# counted functions: (column, pattern of the function's name in Blender 5.0's Cycles)
COUNTED = (
    ("evals", re.compile(r"svm_eval_nodes<.*ShaderType\)1\b")),  # 1 = SHADER_TYPE_VOLUME
    ("attr", re.compile(r"svm_node_attr<")),
    ("vec3", re.compile(r"trilinear_nanovdb<ccl::float3")),
    ("img", re.compile(r"svm_node_tex_image\(")),
)


def _args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument(
        "--quality",
        choices=("PREVIEW", "DRAFT", "FINAL"),
        default="DRAFT",
        help="whose step size (the sample count is always 1)",
    )
    ap.add_argument(
        "--cases",
        default=None,
        help="comma-separated: DVR, shading styles, and the level parts' names in bench_styles (default: all)",
    )
    ap.add_argument("--sample", choices=("CT_HEAD", "CT_HEAD_SMALL"), default="CT_HEAD", help="the bundled scan")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="cases counted at once")
    ap.add_argument("--render", default=None, help=argparse.SUPPRESS)  # inside valgrind: render this case once
    return ap.parse_args(argv)


def cases() -> dict:
    """name -> look (None: the plain DVR material), the style benchmark's cases."""
    import bench_styles

    from npr_anatomy_addon.look.levels import SHADING_STYLES

    return {"DVR": None, **{s: bench_styles._styled(s) for s in SHADING_STYLES}, **dict(bench_styles._part_looks())}


def _render_once(args) -> int:
    """One frame of one case, one thread, one sample (what valgrind counts)."""
    import bench_styles

    look = cases()[args.render]
    bench = bench_styles.Bench(argparse.Namespace(size=args.size, quality=args.quality, sample=args.sample))
    ref = look if look is not None else bench_styles._styled("NONE")
    bench.setup("CYCLES", ref, bench.dvr_mat if look is None else bench.npr_mat, apply=look is not None)
    sc = bench.sc
    sc.cycles.samples = 1
    sc.render.threads_mode, sc.render.threads = "FIXED", 1  # one thread: the same counts every run
    bench.once()
    return 0


def parse(path: str) -> dict:
    """Total instructions ("Ir") and the calls to each counted function, from a callgrind output file.

    (Read by hand: callgrind's own ``callgrind_annotate`` prints costs, not call counts per callee.)"""
    names, calls, target, total = {}, collections.Counter(), None, 0
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = re.match(r"(c?fn)=\((\d+)\)(?: (.*))?", line)
            if m:
                kind, idx, name = m.groups()
                if name:
                    names[idx] = name
                if kind == "cfn":
                    target = idx
                continue
            if line.startswith("calls=") and target is not None:
                calls[target] += int(line.split()[0][6:])
            elif line.startswith(("summary:", "totals:")):
                total = max(total, int(line.split()[1]))
    out = {"Ir": total}
    for col, pattern in COUNTED:
        out[col] = sum(n for idx, n in calls.items() if pattern.search(names.get(idx, "")))
    return out


def _count(args, name: str, folder: str) -> dict:
    out = os.path.join(folder, re.sub(r"\W+", "_", name) + ".callgrind")
    cmd = [
        "valgrind",
        "--tool=callgrind",
        f"--callgrind-out-file={out}",
        "--collect-atstart=no",
        f"--toggle-collect={KERNEL}",
        sys.executable,
        os.path.abspath(__file__),
        "--render",
        name,
        "--size",
        str(args.size),
        "--quality",
        args.quality,
        "--sample",
        args.sample,
    ]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0 or not os.path.exists(out):
        tail = (run.stderr or run.stdout).strip().splitlines()[-3:]
        raise RuntimeError(f"{name}: valgrind exited {run.returncode}: {' / '.join(tail)}")
    return parse(out)


def main(argv=None) -> int:
    args = _args(argv)
    if args.render:
        return _render_once(args)
    if shutil.which("valgrind") is None:
        print("bench_work: needs valgrind (apt install valgrind)", file=sys.stderr)
        return 2
    known = cases()
    names = [c.strip() for c in args.cases.split(",")] if args.cases else list(known)
    unknown = [n for n in names if n not in known]
    if unknown:
        print(f"bench_work: unknown cases {unknown}; known: {', '.join(known)}", file=sys.stderr)
        return 2
    if "DVR" not in names:
        names.insert(0, "DVR")
    print(
        f"{args.sample} at {args.size}x{args.size}, {args.quality}'s step, 1 sample, 1 thread, counted by callgrind "
        f"inside Cycles' kernel"
    )
    with tempfile.TemporaryDirectory(prefix="npr-work-") as folder, ThreadPoolExecutor(max(1, args.jobs)) as pool:
        counts = dict(zip(names, pool.map(lambda n: _count(args, n, folder), names)))
    # every case evaluates the shader and reads the density; vector grids and images only some
    missing = [col for col in ("evals", "attr") if not all(c[col] for c in counts.values())]
    if missing:
        print(f"bench_work: no calls found to {missing} (renamed in this Blender?)", file=sys.stderr)
    base = counts["DVR"]["Ir"]
    print(f"{'case':12} {'evals':>8} {'float':>6} {'vec3':>6} {'img':>6} {'Ir':>7} {'Ir x':>6}")
    for name, c in counts.items():
        ev = max(c["evals"], 1)
        print(
            f"{name:12} {c['evals']:8d} {(c['attr'] - c['vec3']) / ev:6.2f} {c['vec3'] / ev:6.2f} "
            f"{c['img'] / ev:6.2f} {c['Ir'] / ev:7.0f} {c['Ir'] / base:5.2f}x",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
