# SPDX-License-Identifier: GPL-3.0-or-later
"""Quality benchmark: how clean each render setting is, and what it costs.

    .venv/bin/python bench/bench_quality.py                    # the presets, 512², CT head / hatching / MRI
    .venv/bin/python bench/bench_quality.py --candidates 1x1,2x1,4x1,8x1,1x2,2x1d   # samples x step [d=denoise]

For each case (a scan and a look), renders a converged reference -- the mean of two independent renders
(different seeds) at ``--ref-samples`` samples and step 1 -- and prints how the two agree (PSNR of one
against the other), then for each preset (or candidate) its wall time (median of ``--repeat`` after one
untimed render that compiles the shaders, before the first) and its PSNR against the reference: on premultiplied RGBA in
[0, 1] (the 8-bit PNG a user gets), over the pixels the scan covers (reference alpha above 1/255).
The presets' targets (``render.QUALITY``): PREVIEW >= 30 dB, DRAFT >= 36 dB, FINAL >= 42 dB.

``--floor`` also times, after each case's settings, Cycles' own floor at each preset's samples and step:
the plain transfer-function material (``shader_nodes.dvr``: one density lookup, a colour ramp) with the
look's transfer function, without denoising, interleaved with the look's own raw render, so what a
preset costs can be told apart from what the look's shading adds.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")

# (name, scan: "bundled:KEY" or a path under the shared data, modality, look file or None = default look)
CASES = {
    "ct_head": ("bundled:CT_HEAD", "OTHER", None),
    "ct_hatching": ("bundled:CT_HEAD", "OTHER", "hatched_skull.toml"),
    "mri_brain": ("mri_brain/T2.nii.gz", "MRI_T2", "mri_brain_gyri.toml"),
}
TARGETS = {"PREVIEW": 30.0, "DRAFT": 36.0, "FINAL": 42.0}


def _args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument(
        "--engine",
        choices=("CYCLES", "EEVEE"),
        default="CYCLES",
        help="whose presets (and "
        "reference: for EEVEE, --ref-samples render samples at 256 volumetric samples and 1 px froxels, "
        "and half as many for the agreement)",
    )
    ap.add_argument("--ref-samples", type=int, default=64)
    ap.add_argument(
        "--candidates",
        default=None,
        help="comma-separated SAMPLESxSTEP[d][aTHRESHOLD] (d: colour-only denoising, a: adaptive "
        "sampling) instead of the presets",
    )
    ap.add_argument("--ref-cache", default="", help="a folder keeping the reference renders between runs")
    ap.add_argument("--repeat", type=int, default=1, help="timed renders per setting (the median is shown)")
    ap.add_argument(
        "--floor",
        action="store_true",
        help="also time the plain DVR material (Cycles' floor) at each preset's samples and step, raw",
    )
    ap.add_argument(
        "--shared", default=SHARED, help="the shared scans' folder (cases whose scan is missing are skipped)"
    )
    return ap.parse_args(argv)


def psnr(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float:
    """PSNR in dB of ``a`` against ``b`` (RGBA in [0, 1]) over the pixels of ``mask``."""
    mse = float(np.mean((a[mask] - b[mask]) ** 2))
    return float("inf") if mse == 0 else 10.0 * np.log10(1.0 / mse)


def premultiplied(path: str) -> np.ndarray:
    """An RGBA PNG as premultiplied float RGBA in [0, 1]."""
    from PIL import Image

    im = np.asarray(Image.open(path).convert("RGBA"), dtype=np.float32) / 255.0
    im[..., :3] *= im[..., 3:]
    return im


def _parse(spec: str) -> dict:
    """Cycles: ``SAMPLESxSTEP`` and flags: d, b or f = colour-only denoising of HIGH, BALANCED or FAST
    quality, n = blue-noise sampling pattern, aTHRESHOLD = adaptive sampling (the samples are then the
    most). EEVEE: ``eTAAxVOLUMETRICtTILE`` (render samples, volumetric samples, froxel tile px)."""
    if spec.startswith("e"):
        taa, rest = spec[1:].split("x")
        vol, tile = rest.split("t")
        return {"engine": "EEVEE", "taa": int(taa), "vol": int(vol), "tile": tile}
    spec, _, adaptive = spec.partition("a")
    flags = spec.lstrip("0123456789x.")
    samples, step = spec[: len(spec) - len(flags)].split("x")
    denoise = next((q for f, q in (("d", "HIGH"), ("b", "BALANCED"), ("f", "FAST")) if f in flags), "")
    return {
        "samples": int(samples),
        "step": float(step),
        "denoise": denoise,
        "blue_noise": "n" in flags,
        "adaptive": float(adaptive) if adaptive else 0.0,
    }


def _median(times: list) -> float:
    return sorted(times)[len(times) // 2]


class Case:
    """One scan with one look in a fresh file, rendered with given settings."""

    def __init__(self, name, args):
        import bpy

        from npr_anatomy_addon.io.import_settings import ImportSettings
        from npr_anatomy_addon.io.samples import SAMPLES
        from npr_anatomy_addon.look import config_files as config
        from npr_anatomy_addon.look.model import Look
        from npr_anatomy_addon.scene import camera as camera_mod
        from npr_anatomy_addon.scene import scan_object
        from npr_anatomy_addon.volume import pipeline

        scan, modality, look_file = CASES[name]
        path = SAMPLES[scan.split(":")[1]].path if scan.startswith("bundled:") else os.path.join(args.shared, scan)
        if not os.path.exists(path):
            raise FileNotFoundError(path)
        self.name, self.args = name, args
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.sc = sc = bpy.context.scene
        cam = None
        if look_file:
            ill = config.load(os.path.join(ROOT, "sample_configs", look_file), need_scan=False)
            self.look, cam = ill.look, ill.camera
        else:
            self.look = Look().validate()
        self.obj = scan_object.create_scan_object(pipeline.prepare_volume(path, ImportSettings(modality=modality)))
        scan_object.apply_look(self.obj, self.look)
        sc.render.resolution_x = sc.render.resolution_y = args.size
        if cam is None:
            camera_mod.frame_camera(sc, self.obj, "ANTERIOR")
        else:
            camera_mod.frame_camera(sc, self.obj, cam.view, azimuth=cam.azimuth, elevation=cam.elevation, zoom=cam.zoom)
        self.dir = tempfile.mkdtemp(prefix="npr-bench-quality-")
        self.n, self.warm = 0, False
        self.material = self.obj.data.materials[0]

    def floor(self, quality: str, repeat: int) -> tuple[float, float]:
        """(look, plain DVR) median wall seconds at ``quality``'s samples and step, both without
        denoising, rendered alternately (each once untimed first: shader compilation)."""
        import bpy

        from npr_anatomy_addon.render import engine as render_mod
        from npr_anatomy_addon.scene import scan_object
        from shader_nodes import dvr

        tf = self.look.transfer_function
        plain = dvr.build_dvr_material(
            "NPR bench plain DVR", tf.points(), tf.opacity_scale, scan_object.scan_meta(self.obj)["scale"]
        )
        samples, step = render_mod.cycles_samples(quality, self.look), render_mod.cycles_step(quality, self.look)
        times = ([], [])
        try:
            for i in range(repeat + 1):
                for k, mat in enumerate((self.material, plain)):
                    self.obj.data.materials[0] = mat
                    _, t = self.render(samples=samples, step=step)
                    if i:
                        times[k].append(t)
        finally:
            self.obj.data.materials[0] = self.material
            bpy.data.materials.remove(plain)
        return _median(times[0]), _median(times[1])

    def render(
        self,
        quality: str | None = None,
        samples: int = 0,
        step: float = 1.0,
        denoise: str = "",
        blue_noise: bool = False,
        adaptive: float = 0.0,
        seed: int = 0,
        engine: str = "CYCLES",
        taa: int = 0,
        vol: int = 0,
        tile: str = "",
    ) -> tuple[str, float]:
        """Render with a preset (``quality``) or explicit settings; (png path, wall seconds)."""
        from npr_anatomy_addon.render import engine as render_mod
        from npr_anatomy_addon.scene import compositor

        engine = self.args.engine if quality else engine
        render_mod.configure_render(self.sc, self.obj, quality or "FINAL", engine, self.look)
        c = self.sc.cycles
        if quality is None and engine == "EEVEE":
            e = self.sc.eevee
            e.taa_render_samples, e.volumetric_samples, e.volumetric_tile_size = taa, vol, tile
        elif quality is None:
            c.samples, c.volume_step_rate = samples, step
            render_mod.set_denoising(self.sc, denoise)
            c.sampling_pattern = "BLUE_NOISE" if blue_noise else "TABULATED_SOBOL"
            c.use_adaptive_sampling = adaptive > 0
            if adaptive:
                c.adaptive_threshold, c.adaptive_min_samples = adaptive, 0
        c.seed = seed
        compositor.setup_post(self.sc, self.look, "TRANSPARENT")  # denoising: the alpha too
        self.n += 1
        out = os.path.join(self.dir, f"{self.n:03d}.png")
        t = time.perf_counter()  # a preset at its own scale (PREVIEW: a share of the pixels, resampled)
        render_mod.render_to_file(
            self.sc, out, scale=render_mod.render_scale(quality, self.look, engine) if quality else 1.0
        )
        return out, time.perf_counter() - t

    def timed(self, repeat: int, **kw) -> tuple[str, float]:
        if not self.warm:  # untimed: compiles the shaders (the settings change no shader)
            self.render(**kw)
            self.warm = True
        runs = [self.render(**kw) for _ in range(repeat)]
        return runs[-1][0], _median([t for _, t in runs])


def _reference(case, args, seed) -> str:
    """A reference render (kept in ``--ref-cache`` when given, for reruns with other candidates)."""
    import shutil

    keep = args.ref_cache and os.path.join(
        args.ref_cache, f"{case.name}_{args.engine}_{args.size}_{args.ref_samples}_{seed}.png"
    )
    if keep and os.path.exists(keep):
        return keep
    if args.engine == "EEVEE":  # deterministic: one converged render, and one at half its samples
        png, _ = case.render(engine="EEVEE", taa=args.ref_samples // seed, vol=256, tile="1")
    else:
        png, _ = case.render(samples=args.ref_samples, seed=seed)
    if keep:
        os.makedirs(args.ref_cache, exist_ok=True)
        shutil.copyfile(png, keep)
    return png


def main(argv=None) -> int:
    args = _args(argv)
    from npr_anatomy_addon.render import engine as render_mod

    settings = (
        [(s, _parse(s)) for s in args.candidates.split(",")]
        if args.candidates
        else [(q, {"quality": q}) for q in render_mod.QUALITY]
    )
    eevee = args.engine == "EEVEE"
    if eevee:
        print(
            f"{args.size}x{args.size}, EEVEE, reference: {args.ref_samples} render samples, 256 volumetric "
            f"samples, 1 px froxels; PSNR on premultiplied RGBA over the covered pixels"
        )
    else:
        print(
            f"{args.size}x{args.size}, Cycles, reference: mean of 2 renders of {args.ref_samples} samples "
            f"(seeds 1, 2), step 1; PSNR on premultiplied RGBA over the covered pixels"
        )
    for name in args.cases.split(","):
        try:
            case = Case(name, args)
        except FileNotFoundError as e:
            print(f"{name}: skipped, no scan at {e}")
            continue
        a, b = (_reference(case, args, seed) for seed in (1, 2))
        ra, rb = premultiplied(a), premultiplied(b)
        ref = ra if eevee else (ra + rb) / 2
        mask = ref[..., 3] > 1.0 / 255.0
        agree = "the reference and half its samples agree" if eevee else "the two references agree"
        print(f"{name}: {int(mask.sum())} covered pixels; {agree} to {psnr(ra, rb, mask):.1f} dB")
        what = f"{'taa':>7} {'vol':>5} {'tile':>8}" if eevee else f"{'samples':>7} {'step':>5} {'denoise':>8}"
        print(f"  {'setting':14} {what} {'wall s':>7} {'PSNR dB':>8} {'alpha dB':>8}")
        for label, kw in settings:
            png, t = case.timed(args.repeat, **kw)
            c, e = case.sc.cycles, case.sc.eevee
            img = premultiplied(png)
            p, pa = psnr(img, ref, mask), psnr(img[..., 3:], ref[..., 3:], mask)
            target = TARGETS.get(label)
            flag = "" if target is None else ("  ok" if p >= target else f"  under {target:.0f}")
            if eevee:
                what = f"{e.taa_render_samples:7d} {e.volumetric_samples:5d} {e.volumetric_tile_size:>8}"
            else:
                what = (
                    f"{c.samples:7d} {c.volume_step_rate:5.2f} {(c.denoising_quality if c.use_denoising else '-'):>8}"
                )
            print(f"  {label:14} {what} {t:7.2f} {p:8.2f} {pa:8.2f}{flag}", flush=True)
        if args.floor and not eevee:
            print("  raw, without denoising (median of --repeat): the look / the plain DVR material (Cycles' floor)")
            for q in render_mod.QUALITY:
                look_t, plain_t = case.floor(q, args.repeat)
                print(f"  {q:14} {look_t:7.2f} s / {plain_t:5.2f} s  ({look_t / plain_t:.2f}x)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
