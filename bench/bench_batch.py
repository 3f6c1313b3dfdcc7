# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch benchmark: warm workers (``batch``) against one ``render`` process per job.

    .venv/bin/python bench/bench_batch.py                 # 16 jobs at 256x256 DRAFT on the shared scans
    .venv/bin/python bench/bench_batch.py --size 32 --views ANTERIOR --workers 1 --rounds 1   # small

The jobs: the shared CT head and CT abdomen x two looks x the views (4 views: 16 jobs). Each round runs,
interleaved on the same machine with the same settings and a warm import cache (every scan imported
once before timing): one ``python -m npr_anatomy_addon render`` process per job, ``--workers`` at a
time (each process starts ``bpy``, imports from the cache, builds the material and renders), and
``batch`` with that many warm workers, each in a fresh output folder (nothing skipped), the order
alternating between rounds. It prints images per minute per worker count (median over the rounds),
the ratio of batch to per-process at the same parallelism, and to per-process one job at a time
(the first worker count: how ``render`` runs a list of jobs).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")


def _args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--views", default="ANTERIOR,LEFT,POSTERIOR,RIGHT")
    ap.add_argument("--workers", default="1,2", help="worker counts to compare (comma-separated)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument(
        "--scans",
        default=",".join(os.path.join(SHARED, p) for p in ("ct_head/CThead.mha", "ct_abdomen/example_ct.nii.gz")),
    )
    return ap.parse_args(argv)


LOOKS = [os.path.join(ROOT, "sample_configs", n) for n in ("hatched_skull.toml", "phong_bone_xtoon_skin.toml")]


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run(
        [sys.executable, "-m", "npr_anatomy_addon", *args], capture_output=True, text=True, env=env, cwd=ROOT
    )


def _per_process(jobs: list, size: int, workers: int, out: str, cache: str) -> float:
    def one(job):
        scan, look, view = job
        name = f"{os.path.basename(scan).split('.')[0]}-{os.path.basename(look)[:-5]}-{view.lower()}.png"
        r = _cli(
            "render",
            look,
            "--scan",
            scan,
            "--view",
            view,
            "--size",
            f"{size}x{size}",
            "--quality",
            "DRAFT",
            "--output",
            os.path.join(out, name),
            "--cache-dir",
            cache,
        )
        if r.returncode:
            raise RuntimeError(r.stderr[-2000:])

    t = time.perf_counter()
    with ThreadPoolExecutor(workers) as ex:
        list(ex.map(one, jobs))
    return time.perf_counter() - t


def _batch(scans: list, views: list, size: int, workers: int, out: str, cache: str) -> float:
    plan = os.path.join(out, "plan.toml")
    with open(plan, "w") as fh:
        fh.write(
            f"output = 'images'\nscans = {json.dumps(scans)}\nlooks = {json.dumps(LOOKS)}\n"
            f"views = {json.dumps(views)}\nsize = [{size}, {size}]\nquality = 'DRAFT'\n"
        )
    t = time.perf_counter()
    r = _cli("batch", plan, "--workers", str(workers), "--cache-dir", cache, "--no-progress")
    if r.returncode:
        raise RuntimeError(r.stderr[-2000:])
    return time.perf_counter() - t


def main(argv=None) -> int:
    args = _args(argv)
    scans = args.scans.split(",")
    views = args.views.split(",")
    jobs = [(s, lk, v) for s in scans for lk in LOOKS for v in views]
    tmp = tempfile.mkdtemp(prefix="npr-bench-batch-")
    cache = os.path.join(tmp, "cache")
    for s in scans:  # a warm cache for both: the benchmark measures rendering, not importing
        r = _cli("import", s, "--cache-dir", cache)
        if r.returncode:
            raise RuntimeError(r.stderr)
    print(
        f"{len(jobs)} jobs ({len(scans)} scans x {len(LOOKS)} looks x {len(views)} views) at {args.size}x"
        f"{args.size} DRAFT, {os.cpu_count()} cores, median of {args.rounds} interleaved round(s)"
    )
    rows = []
    for workers in (int(w) for w in args.workers.split(",")):
        cold, warm = [], []
        for k in range(args.rounds):  # interleaved: the order alternates between rounds
            runs = [
                lambda: cold.append(_per_process(jobs, args.size, workers, tempfile.mkdtemp(dir=tmp), cache)),
                lambda: warm.append(_batch(scans, views, args.size, workers, tempfile.mkdtemp(dir=tmp), cache)),
            ]
            for run in runs if k % 2 == 0 else runs[::-1]:
                run()
        median = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
        rows.append((workers, 60 * len(jobs) / median(cold), 60 * len(jobs) / median(warm)))
    base = rows[0][1]  # one render process per job, one at a time (or the first worker count given)
    print(
        f"{'workers':>7} {'per-process img/min':>20} {'batch img/min':>14} {'batch/same':>11} "
        f"{'batch/one-at-a-time':>20}"
    )
    for workers, c, w in rows:
        print(f"{workers:7d} {c:20.1f} {w:14.1f} {w / c:10.2f}x {w / base:19.2f}x", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
