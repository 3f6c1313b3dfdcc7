# SPDX-License-Identifier: GPL-3.0-or-later
"""Import benchmark: ``python bench/bench_import.py [--skip-512]`` (or ``make bench``).

For the bundled ``ct_head`` and a synthetic 512^3 int16 CT-like scan, each step in a fresh process:
- import: ``pipeline.prepare_volume`` (read, normalise, gradients/normals, sparse .vdb write), no cache;
- floor: SimpleITK read + cast to float + GradientRecursiveGaussian (sigma 1 voxel) on the same file,
  the least any importer computing smoothed gradients must do.
Prints wall time, peak memory (the import and its grid writer), bytes per voxel above the memory before
the import, the longest GIL hold (UI pause), .vdb size and the ratio import/floor measured in this run.
Targets (2 cores): ratio <= 3.0 for ct_head; 512^3 in <= 90 s; at most 16 bytes per voxel above the baseline;
no GIL hold over 100 ms; with ``--big``, 512x512x1000 within 8 GB.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
CT_HEAD = os.path.join(ROOT, "npr_anatomy_addon", "data", "samples", "ct_head", "CThead.mha")


def make_synthetic(path: str, n: int = 512, nz: int = 0):
    """A CT-like head phantom in HU: air, soft-tissue ellipsoid with noise, a bone shell, bright spots
    (``n`` x ``n`` slices, ``nz`` of them, default ``n``)."""
    import numpy as np
    import SimpleITK as sitk

    nz = nz or n
    rng = np.random.default_rng(0)
    vol = np.full((nz, n, n), -1000, dtype=np.int16)
    c, cz = (n - 1) / 2, (nz - 1) / 2
    ax = np.arange(n, dtype=np.float32)
    zz = ((np.arange(nz, dtype=np.float32) - cz) / (0.42 * nz))[:, None, None] ** 2
    yy = ((ax - c) / (0.38 * n))[None, :, None] ** 2
    xx = ((ax - c) / (0.32 * n))[None, None, :] ** 2
    for z in range(nz):
        r = np.sqrt(zz[z] + yy[0] + xx[0])            # (y, x) slice of the ellipsoid radius
        sl = vol[z]
        sl[r < 1.0] = 40
        sl[(r < 0.93) & (r > 0.85)] = 1100            # skull
        sl[r < 1.0] += rng.normal(0, 25, size=(r < 1.0).sum()).astype(np.int16)
    img = sitk.GetImageFromArray(vol)
    img.SetSpacing((0.5, 0.5, 0.5))
    sitk.WriteImage(img, path)


def _one(mode: str, path: str, orientation: str) -> dict:
    # Modules are loaded before the clock starts (inside Blender they already are): both sides time
    # the work only.
    import SimpleITK as sitk

    out = {}
    if mode == "import":
        from npr_anatomy_addon.io.import_settings import ImportSettings
        from npr_anatomy_addon.volume.pipeline import prepare_volume
        from npr_anatomy_addon.volume.vdb_grids import openvdb_module

        openvdb_module()
    t = time.perf_counter()
    if mode == "import":
        watch = Watch()
        with tempfile.TemporaryDirectory() as cache:
            pv = prepare_volume(path, ImportSettings(orientation=orientation), cache, use_cache=False)
            out["wall"] = time.perf_counter() - t
            out.update(watch.stop())
            out["vdb_bytes"] = os.path.getsize(pv.vdb_path)
            out["voxels"] = int(pv.meta["size"][0] * pv.meta["size"][1] * pv.meta["size"][2])
    else:
        img = sitk.Cast(sitk.ReadImage(path), sitk.sitkFloat32)
        g = sitk.GradientRecursiveGaussian(img, min(img.GetSpacing()))
        del g, img
        out["wall"] = time.perf_counter() - t
    out["peak_rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return out


def _rss(pid="self") -> int:
    """Resident bytes of a process (0 once it is gone)."""
    try:
        with open(f"/proc/{pid}/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, IndexError, ValueError):
        return 0


def _children() -> list:
    pids = []
    for task in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{task}/children") as fh:
                pids += fh.read().split()
        except OSError:
            pass
    return pids


class Watch:
    """A thread that, every 5 ms, adds up the resident memory of this process and its children (the
    grid writer) and notes how long it could not run: the longest pause a UI in this process would see
    (a C call holding Python's GIL). Baseline: this process's memory when started."""

    def __init__(self):
        import threading

        self.base = _rss()
        self.peak, self.pause, self.running = self.base, 0.0, True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        last = time.perf_counter()
        while self.running:
            time.sleep(0.005)
            now = time.perf_counter()
            self.pause = max(self.pause, now - last - 0.005)
            last = now
            self.peak = max(self.peak, _rss() + sum(_rss(p) for p in _children()))

    def stop(self) -> dict:
        self.running = False
        self.thread.join()
        return {"base_rss": self.base, "peak_total": self.peak, "max_pause": self.pause}


def run(mode, path, orientation=""):
    r = subprocess.run([sys.executable, __file__, "--one", mode, path, "--orientation", orientation],
                       capture_output=True, text=True)
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("BENCH ")]
    if r.returncode != 0 or not lines:
        raise SystemExit(f"{mode} of {path} failed:\n{r.stderr[-3000:]}")
    return json.loads(lines[-1][6:])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--one", nargs=2, metavar=("MODE", "PATH"), help=argparse.SUPPRESS)
    ap.add_argument("--make", nargs=3, metavar=("PATH", "N", "NZ"), help=argparse.SUPPRESS)
    ap.add_argument("--orientation", default="", help=argparse.SUPPRESS)
    ap.add_argument("--skip-512", action="store_true", help="only ct_head (quick)")
    ap.add_argument("--big", action="store_true", help="also a synthetic 512x512x1000 int16 scan (target: within "
                                                       "8 GB here)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement (the median is shown)")
    args = ap.parse_args()
    if args.one:
        print("BENCH " + json.dumps(_one(args.one[0], args.one[1], args.orientation)))
        return
    if args.make:
        make_synthetic(args.make[0], int(args.make[1]), int(args.make[2]))
        return

    def make(path, n=512, nz=0):
        # in a process of its own: Linux carries a process's peak RSS (ru_maxrss) over fork and exec,
        # so a large scan made here would show as every later measurement's peak
        subprocess.run([sys.executable, __file__, "--make", path, str(n), str(nz)], check=True)

    cases = [("ct_head 256x256x113", CT_HEAD, "LPI", args.repeat)]
    tmp = tempfile.mkdtemp(prefix="npr-bench-")
    if not args.skip_512:
        synth = os.path.join(tmp, "synthetic512.mha")
        t = time.perf_counter()
        make(synth)
        print(f"(made synthetic 512^3 int16 scan in {time.perf_counter() - t:.1f} s)")
        cases.append(("synthetic 512^3 int16", synth, "", 1))
    if args.big:
        big = os.path.join(tmp, "synthetic512x1000.mha")
        make(big, 512, 1000)
        cases.append(("synthetic 512x512x1000", big, "", 1))
    print("peak: the import's process and its grid writer together, B/vox: above the process's memory before "
          "the import; pause: the longest the import held Python's GIL (the UI would freeze)")
    print(f"{'scan':24} {'import s':>9} {'floor s':>8} {'ratio':>6} {'peak':>7} {'B/vox':>6} {'pause ms':>8} "
          f"{'floor RSS':>9} {'.vdb MB':>8} {'vdb/dense':>9}")
    for name, path, orient, reps in cases:
        imp = sorted((run("import", path, orient) for _ in range(reps)), key=lambda r: r["wall"])[reps // 2]
        flo = sorted((run("floor", path) for _ in range(reps)), key=lambda r: r["wall"])[reps // 2]
        dense = imp["voxels"] * 4 * 5
        per_voxel = (max(imp["peak_total"], imp["peak_rss"]) - imp["base_rss"]) / imp["voxels"]
        print(f"{name:24} {imp['wall']:9.2f} {flo['wall']:8.2f} {imp['wall'] / flo['wall']:6.2f} "
              f"{max(imp['peak_total'], imp['peak_rss']) / 2**30:6.2f}G {per_voxel:6.1f} "
              f"{imp['max_pause'] * 1e3:8.0f} {flo['peak_rss'] / 2**30:8.2f}G "
              f"{imp['vdb_bytes'] / 1e6:8.1f} {imp['vdb_bytes'] / dense:9.3f}", flush=True)
    for f in os.listdir(tmp):
        os.remove(os.path.join(tmp, f))
    os.rmdir(tmp)


if __name__ == "__main__":
    main()
