# SPDX-License-Identifier: GPL-3.0-or-later
"""Import benchmark: ``python bench/bench_import.py [--size 384] [--repeat 3]`` (or ``make bench``).

For the bundled ``ct_head`` and a synthetic ``--size``^3 int16 CT-like scan (0: none), each step in a
fresh process, the steps of one repeat run one after the other (interleaved, so the machine's load
touches them alike):
- floor: SimpleITK read + cast to float + GradientRecursiveGaussian (sigma 1 voxel) on the same file,
  the least any importer computing smoothed gradients must do;
- import: ``pipeline.prepare_volume`` (read, normalise, gradients/normals, sparse .vdb write), no cache,
  as ``python -m npr_anatomy_addon import`` and a batch worker run it;
- ui: the same as the panel's import job runs it (``responsive=True``: its work where a UI's thread
  keeps running);
- bioxel, where ``--bioxelnodes DIR`` (or ``NPR_BENCH_BIOXELNODES``) names a folder made by
  ``bench/setup_bioxelnodes.sh``: BioxelNodes 2.0.3's own import of the same file, its dialogs' defaults
  (``bioxel_baseline.py`` says which of its functions run), and the ratio of ours to it.
Prints the median wall time of each, the ratio to the floor, peak memory (the import's process and
any child it starts), bytes per voxel above the memory before the import, the longest GIL hold (the
pause a UI in that process would see), the .vdb size, and the load average before and after.
The times come from runs with nothing watching them; the memory and the pause from one more run of each
mode after the timed ones, watched by two threads (``Watch``: sampling the memory of the process and its
children cost the import itself 0.75-0.85 s of CPU on CThead when it ran in the timed runs, which the
floor did not pay).
Targets (2 cores): import and ui at most 2x the floor on ct_head and 384^3; at most 16 bytes per voxel;
no GIL hold over 100 ms in ui; with ``--big``, 512x512x1000 within 8 GB.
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
sys.path.insert(0, os.path.join(ROOT, "bench"))
import bioxel_baseline  # noqa: E402  (BioxelNodes' import, the bioxel mode)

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
        r = np.sqrt(zz[z] + yy[0] + xx[0])  # (y, x) slice of the ellipsoid radius
        sl = vol[z]
        sl[r < 1.0] = 40
        sl[(r < 0.93) & (r > 0.85)] = 1100  # skull
        sl[r < 1.0] += rng.normal(0, 25, size=(r < 1.0).sum()).astype(np.int16)
    img = sitk.GetImageFromArray(vol)
    img.SetSpacing((0.5, 0.5, 0.5))
    sitk.WriteImage(img, path)


def _one(mode: str, path: str, orientation: str, watched: bool = False) -> dict:
    # Modules are loaded before the clock starts (inside Blender they already are): both sides time
    # the work only.
    import SimpleITK as sitk

    if mode == "bioxel":
        out = bioxel_baseline.run_one(path, bioxel_baseline.folder(None), _cpu, Watch if watched else None)
        out["peak_rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        return out

    out = {}
    if mode != "floor":
        from npr_anatomy_addon.io.import_settings import ImportSettings
        from npr_anatomy_addon.volume.pipeline import prepare_volume
        from npr_anatomy_addon.volume.vdb_grids import openvdb_module

        openvdb_module()
    cpu = _cpu()
    t = time.perf_counter()
    if mode != "floor":
        watch = Watch() if watched else None
        with tempfile.TemporaryDirectory() as cache:
            pv = prepare_volume(
                path,
                ImportSettings(orientation=orientation),
                cache,
                use_cache=False,
                **({"responsive": True} if mode == "ui" else {}),
            )
            out["wall"] = time.perf_counter() - t
            if watch is not None:
                out.update(watch.stop())
            out["vdb_bytes"] = os.path.getsize(pv.vdb_path)
            out["voxels"] = int(pv.meta["size"][0] * pv.meta["size"][1] * pv.meta["size"][2])
    else:
        img = sitk.Cast(sitk.ReadImage(path), sitk.sitkFloat32)
        g = sitk.GradientRecursiveGaussian(img, min(img.GetSpacing()))
        del g, img
        out["wall"] = time.perf_counter() - t
    out["cpu"] = _cpu() - cpu
    out["peak_rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return out


def _cpu() -> float:
    """CPU seconds of this process and its finished children (less touched by the machine's load than
    the wall time, which is the figure a user feels)."""
    return sum(
        r.ru_utime + r.ru_stime
        for r in (resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN))
    )


def _rss(pid="self") -> int:
    """Proportional set size of a process in bytes (resident memory, pages it shares with another process
    -- the writer's shared memory -- split between them, so they count once; 0 once it is gone)."""
    try:
        with open(f"/proc/{pid}/smaps_rollup") as fh:
            for line in fh:
                if line.startswith("Pss:"):
                    return int(line.split()[1]) * 1024
    except (OSError, IndexError, ValueError):
        pass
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
    """Two threads: one that every 5 ms notes how long it could not run (the longest pause a UI in this process
    would see: a C call holding Python's GIL; it does nothing else, so no pause hides in a read of its own), one
    that every 5 ms adds up the memory of this process and its children (the grid writer), so that a short peak
    is caught (sampled every 20 ms, the 384^3 ui import's peak read 16.1 bytes per voxel where every 5 ms read
    19.3). Their runs are not timed: reading the memory costs the kernel a walk of the page tables. Baseline:
    this process's memory when started."""

    def __init__(self):
        import threading

        self.base = _rss()
        with open("/proc/self/statm") as fh:  # resident now, to compare with the peak RSS at the end
            self.base_rss = int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        self.peak, self.pause, self.running = self.base, 0.0, True
        self.threads = [threading.Thread(target=f, daemon=True) for f in (self._pauses, self._memory)]
        for t in self.threads:
            t.start()

    def _pauses(self):
        last = time.perf_counter()
        while self.running:
            time.sleep(0.005)
            now = time.perf_counter()
            self.pause = max(self.pause, now - last - 0.005)
            last = now

    def _memory(self):
        while self.running:
            time.sleep(0.005)
            self.peak = max(self.peak, _rss() + sum(_rss(p) for p in _children()))

    def stop(self) -> dict:
        self.running = False
        for t in self.threads:
            t.join()
        return {"base_pss": self.base, "base_rss": self.base_rss, "peak_total": self.peak, "max_pause": self.pause}


def _has(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None


def run(mode, path, orientation="", watched=False):
    r = subprocess.run(
        [sys.executable, __file__, "--one", mode, path, "--orientation", orientation]
        + (["--watched"] if watched else []),
        capture_output=True,
        text=True,
    )
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("BENCH ")]
    if r.returncode != 0 or not lines:
        raise SystemExit(f"{mode} of {path} failed:\n{r.stderr[-3000:]}")
    return json.loads(lines[-1][6:])


def _report(name, runs, watched, reps, above):
    """The rows of one scan: the floor, then each import mode, its times the medians of ``runs``, its memory
    and pause those of its ``watched`` run (``above`` collects the bytes above the baseline per mode, for
    the marginal figure)."""
    med = {m: sorted(r, key=lambda r: r["wall"])[reps // 2] for m, r in runs.items()}
    flo = med["floor"]
    cpu_floor = sorted(r["cpu"] for r in runs["floor"])[reps // 2]
    print(
        f"{name:24} {'floor':6} {flo['wall']:7.2f} {1.0:7.2f} {cpu_floor:6.2f} {1.0:6.2f} "
        f"{flo['peak_rss'] / 2**30:6.2f}G",
        flush=True,
    )
    for m in [m for m in runs if m != "floor"]:
        imp, mem = med[m], watched[m]
        cpu = sorted(r["cpu"] for r in runs[m])[reps // 2]
        dense = imp.get("dense_bytes", imp["voxels"] * 4 * 5)
        # above the baseline: the sampled PSS of the process and its children, or this process's peak RSS
        # (which catches what falls between two samples), whichever is more
        grew = max(mem["peak_total"] - mem["base_pss"], mem["peak_rss"] - mem["base_rss"])
        peak = max(mem["peak_total"], mem["peak_rss"])
        above.setdefault(m, []).append((imp["voxels"], grew))
        print(
            f"{'':24} {m:6} {imp['wall']:7.2f} {imp['wall'] / flo['wall']:7.2f} {cpu:6.2f} "
            f"{cpu / cpu_floor:6.2f} {peak / 2**30:6.2f}G {grew / imp['voxels']:6.1f} "
            f"{_pause(m, mem)} {imp['vdb_bytes'] / 1e6:8.1f} {imp['vdb_bytes'] / dense:9.3f}",
            flush=True,
        )
    if "bioxel" in med:
        _versus_bioxel(med, {m: sorted(r["cpu"] for r in runs[m])[reps // 2] for m in runs})


def _pause(mode, mem) -> str:
    # BioxelNodes runs its import in a second Blender (here in the measured process): no UI waits on it
    return f"{'(worker)':>8}" if mode == "bioxel" else f"{mem['max_pause'] * 1e3:8.0f}"


def _versus_bioxel(med, cpu):
    """The line comparing our imports with BioxelNodes' (medians of one scan), and the layer it made."""
    bx = med["bioxel"]
    ours = [m for m in med if m not in ("floor", "bioxel")]
    shape = "x".join(str(v) for v in bx["layer_shape"])
    print(
        f"{'':24} ours / BioxelNodes: "
        + ", ".join(f"{m} {med[m]['wall'] / bx['wall']:.2f} (cpu {cpu[m] / cpu['bioxel']:.2f})" for m in ours)
        + f"; its layer {shape} (Bioxel Size {bx['bioxel_size']:g}"
        + (", given)" if bx.get("size_given") else ", its dialog's default)"),
        flush=True,
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--one", nargs=2, metavar=("MODE", "PATH"), help=argparse.SUPPRESS)
    ap.add_argument("--make", nargs=3, metavar=("PATH", "N", "NZ"), help=argparse.SUPPRESS)
    ap.add_argument("--orientation", default="", help=argparse.SUPPRESS)
    ap.add_argument("--watched", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--size", type=int, default=384, help="edge of the synthetic cube scan (0: only ct_head)")
    ap.add_argument("--no-ct-head", action="store_true", help="only the synthetic scan(s)")
    ap.add_argument(
        "--modes",
        default="import,ui",
        help="which imports to time, besides the floor: import, ui (and bioxel, added with --bioxelnodes)",
    )
    ap.add_argument(
        "--bioxelnodes",
        metavar="DIR",
        help="also time BioxelNodes 2.0.3's import, from DIR (made by bench/setup_bioxelnodes.sh; "
        f"default: ${bioxel_baseline.ENV})",
    )
    ap.add_argument(
        "--bioxelnodes-size",
        metavar="MM",
        type=float,
        help="BioxelNodes' Bioxel Size (the voxel edge it resamples the scan to; default: its dialog's, the "
        "scan's smallest spacing but at least 1 mm)",
    )
    ap.add_argument(
        "--big", action="store_true", help="also a synthetic 512x512x1000 int16 scan (target: within 8 GB here)"
    )
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement (the median is shown)")
    args = ap.parse_args()
    if args.one:
        print("BENCH " + json.dumps(_one(args.one[0], args.one[1], args.orientation, args.watched)))
        return
    if args.make:
        make_synthetic(args.make[0], int(args.make[1]), int(args.make[2]))
        return
    bioxel = bioxel_baseline.folder(args.bioxelnodes)
    if bioxel:  # the fresh processes find it in their environment
        os.environ[bioxel_baseline.ENV] = bioxel
        if args.bioxelnodes_size:
            os.environ[bioxel_baseline.SIZE_ENV] = repr(args.bioxelnodes_size)
    elif "bioxel" in args.modes.split(","):
        raise SystemExit(f"mode bioxel: give --bioxelnodes DIR or ${bioxel_baseline.ENV} (bench/setup_bioxelnodes.sh)")

    def make(path, n=512, nz=0):
        # in a process of its own: Linux carries a process's peak RSS (ru_maxrss) over fork and exec,
        # so a large scan made here would show as every later measurement's peak
        subprocess.run([sys.executable, __file__, "--make", path, str(n), str(nz)], check=True)

    cases = [] if args.no_ct_head else [("ct_head 256x256x113", CT_HEAD, "LPI", args.repeat)]
    tmp = tempfile.mkdtemp(prefix="npr-bench-")
    if args.size:
        synth = os.path.join(tmp, f"synthetic{args.size}.mha")
        t = time.perf_counter()
        make(synth, args.size)
        print(f"(made synthetic {args.size}^3 int16 scan in {time.perf_counter() - t:.1f} s)")
        cases.append((f"synthetic {args.size}^3 int16", synth, "", args.repeat))
    if args.big:
        big = os.path.join(tmp, "synthetic512x1000.mha")
        make(big, 512, 1000)
        cases.append(("synthetic 512x512x1000", big, "", 1))
    modes = ["floor", *args.modes.split(",")]
    modes += ["bioxel"] if bioxel and "bioxel" not in modes else []
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())} ({os.cpu_count()} cores)")
    print(
        "median of the repeats; x floor: wall / floor's wall; then, from one more (watched) run of each mode: "
        "peak: the import's process and its children; B/vox: above the process's memory before the import; "
        "pause: the longest the import held Python's GIL (a UI in that process would freeze)"
    )
    print(
        f"{'scan':24} {'mode':6} {'wall s':>7} {'x floor':>7} {'cpu s':>6} {'cpu x':>6} {'peak':>7} {'B/vox':>6} "
        f"{'pause ms':>8} {'.vdb MB':>8} {'vdb/dense':>9}"
    )
    above = {}  # mode -> [(voxels, bytes above the baseline)] of each case, for the marginal bytes per voxel
    for name, path, orient, reps in cases:
        runs = {m: [] for m in modes}
        for _ in range(reps):
            for m in modes:  # interleaved: floor, import, ui, floor, import, ui, ...
                runs[m].append(run(m, path, orient))
        watched = {m: run(m, path, orient, watched=True) for m in modes if m != "floor"}  # memory and pause
        _report(name, runs, watched, reps, above)
    for m, sizes in above.items():
        if len(sizes) > 1:
            (v0, b0), (v1, b1) = sizes[0], sizes[-1]
            print(f"{m}: marginal memory {(b1 - b0) / (v1 - v0):.1f} bytes per voxel ({cases[0][0]} -> {cases[-1][0]})")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(bioxel_baseline.describe(bioxel, _has("bioxelnodes")))
    for f in os.listdir(tmp):
        os.remove(os.path.join(tmp, f))
    os.rmdir(tmp)


if __name__ == "__main__":
    main()
