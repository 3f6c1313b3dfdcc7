# SPDX-License-Identifier: GPL-3.0-or-later
"""EEVEE against Cycles: how close EEVEE's froxel volumes come to Cycles' picture of the same look.

    .venv/bin/python bench/bench_eevee.py --size 256                       # the presets, every case
    .venv/bin/python bench/bench_eevee.py --size 128 --cases toon_bone --candidates t4s32a16,t2s128a16,t1s96a16rown

For each case (a scan, a look, its camera) renders Cycles FINAL (the reference; ``--ref-step 0.5``: at half a
voxel's step, converged in depth), then, interleaved in one
process, Cycles PREVIEW and DRAFT and EEVEE at each preset (or at each ``--candidates`` setting), and prints
each one's PSNR against the reference -- premultiplied RGBA in [0, 1] (the 8-bit PNG a user gets), over the
pixels either image covers (alpha above 1/255 in one of them, so haze outside the subject counts) --, its
wall time (after one untimed render per engine that compiles the shaders) and, for EEVEE, its froxel grid:
froxels per frame (width / tile x height / tile x slices: what a GPU's frame time scales with), times the
render samples (TAA: what a final render costs; the viewport spreads them over frames), and per frame at
1920x1080 with the same tile and slices (against ``eevee.FROXEL_BUDGET``, the live budget there).
EEVEE runs on Mesa's software GL here: its pictures are a GPU's, its times are not.

A candidate is ``t<tile>s<slices>a<taa>`` with optional ``d<distribution>`` (0 linear .. 1 exponential),
``r<range>`` (``auto``: what a render gets, the slices fitted to the scan's tissue as the camera sees it,
``eevee.fitted_range``; ``own``: EEVEE's own range, the volume objects' boxes, as in the viewport; ``clip``:
the camera's clip range) and ``h`` (volumetric shadows on).
A case ``style:NAME`` is the CT head's default look with the bone level in shading style NAME (and its
contours: every style case draws them); ``looks`` is every other shipped look, each on its scan (``LOOKS``).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")

from bench_quality import premultiplied, psnr  # noqa: E402  (the same PSNR as the quality benchmark)

# name: (scan: "bundled:KEY" or a path under the shared data, modality, look file, label map under the shared data)
CASES = {
    "toon_bone": ("bundled:CT_HEAD", "OTHER", "toon_bone.toml", ""),
    "mri_brain_gyri": ("mri_brain/T2.nii.gz", "MRI_T2", "mri_brain_gyri.toml", ""),
    "ct_labels": ("ct_abdomen/example_ct.nii.gz", "CT", "ct_labels_liver_focus.toml", "ct_abdomen/example_seg.nii.gz"),
}
# every other shipped look (sample_configs/), on the scan it was made for: the head looks on the bundled CT
# head, the looks per kind of scan on the shared scan of that kind (the vessels look on the abdomen CT:
# there is no angiogram among them)
HEAD_LOOKS = (
    "focus_context_skull",
    "hatched_skull",
    "two_tone_head",
    "phong_bone_xtoon_skin",
    "xtoon_skin_opacity_0.02",
    "xtoon_skin_opacity_0.08",
    "xtoon_skin_opacity_0.25",
    "lit_sphere_skull",
    "cutaway_skull",
    "outlined_skull_abstract_skin",
)
LOOKS = {name: ("bundled:CT_HEAD", "OTHER", f"{name}.toml", "") for name in HEAD_LOOKS}
LOOKS.update(
    {
        "ct_head_skull": ("bundled:CT_HEAD", "CT", "ct_head_skull.toml", ""),
        "ct_abdomen_bones": ("ct_abdomen/example_ct.nii.gz", "CT", "ct_abdomen_bones.toml", ""),
        "cta_vessels": ("ct_abdomen/example_ct.nii.gz", "CT", "cta_vessels.toml", ""),
        "industrial_tooth": ("ct_tooth/tooth.nhdr", "OTHER", "industrial_tooth.toml", ""),
        "mri_head_brain": ("mri_head/MR.nii.gz", "MRI_T1", "mri_head_brain.toml", ""),
        "mri_abdomen_organs": ("mri_abdomen/example_mr_sm.nii.gz", "MRI_T1", "mri_abdomen_organs.toml", ""),
    }
)


ENGINE_NAMES = {"CYCLES": "Cycles", "EEVEE": "EEVEE"}


def _args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument(
        "--cases",
        default=None,
        help="comma-separated (default: the three looks and style:NAME for every shading style; "
        "'looks': every other shipped look, each on its scan)",
    )
    ap.add_argument("--candidates", default=None, help="comma-separated EEVEE settings instead of the presets")
    ap.add_argument("--qualities", default="PREVIEW,DRAFT")
    ap.add_argument(
        "--no-warm",
        action="store_true",
        help="no untimed first render per engine (half the renders; "
        "the first one's time then holds the shader compiles)",
    )
    ap.add_argument("--ref-cache", default="", help="a folder keeping the Cycles FINAL renders between runs")
    ap.add_argument(
        "--ref-step",
        type=float,
        default=0.0,
        help="the reference's Cycles step (x voxel size; default FINAL's): 0.5 samples depth finely enough "
        "for the soft label edges and thin surfaces that FINAL's one-voxel steps skip over",
    )
    ap.add_argument("--shared", default=SHARED)
    ap.add_argument(
        "--sheet",
        default="",
        help="also write a contact sheet PNG: per case (--sheet-cases) the "
        "Cycles FINAL reference, then each setting in Cycles and EEVEE",
    )
    ap.add_argument("--sheet-cases", default="toon_bone,mri_brain_gyri,ct_labels,style:HATCHING")
    return ap.parse_args(argv)


def parse_candidate(spec: str) -> dict:
    """``t2s128a16d0.2rownh`` -> the EEVEE settings it names (see the module's docstring)."""
    m = re.fullmatch(r"t(\d+)s(\d+)a(\d+)(?:d([\d.]+))?(?:r(auto|own|clip))?(h?)", spec)
    if m is None:
        raise SystemExit(f"--candidates: {spec!r} is not t<tile>s<slices>a<taa>[d<dist>][r<auto|own|clip>][h]")
    tile, slices, taa, dist, rng, shadows = m.groups()
    return {
        "tile": tile,
        "slices": int(slices),
        "taa": int(taa),
        "dist": None if dist is None else float(dist),
        "range": rng or "auto",
        "shadows": bool(shadows),
    }


class Case:
    """One scan with one look and its camera in a fresh file."""

    def __init__(self, name: str, args):
        import bpy

        from npr_anatomy_addon.io.import_settings import ImportSettings
        from npr_anatomy_addon.io.samples import SAMPLES
        from npr_anatomy_addon.look import config_files as config
        from npr_anatomy_addon.look.model import Look
        from npr_anatomy_addon.scene import camera, scan_object
        from npr_anatomy_addon.volume import pipeline

        style = name.split(":", 1)[1] if name.startswith("style:") else None
        scan, modality, look_file, labels = CASES["toon_bone"] if style else {**CASES, **LOOKS}[name]
        path = SAMPLES[scan.split(":")[1]].path if scan.startswith("bundled:") else os.path.join(args.shared, scan)
        labels = os.path.join(args.shared, labels) if labels else ""
        for p in (path, labels):
            if p and not os.path.exists(p):
                raise FileNotFoundError(p)
        if style:
            self.look, view = Look(), None
            self.look.levels[0].shading = style
            self.look = self.look.validate()
        else:
            ill = config.load(os.path.join(ROOT, "sample_configs", look_file), need_scan=False)
            self.look, view = ill.look, ill.camera
        self.name, self.args = name, args
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.sc = sc = bpy.context.scene
        prepared = pipeline.prepare_volume(path, ImportSettings(modality=modality), labels=labels)
        self.obj = scan_object.create_scan_object(prepared, look=self.look)
        sc.render.resolution_x = sc.render.resolution_y = args.size
        if view is None:
            camera.frame_camera(sc, self.obj, "ANTERIOR")
        else:
            camera.frame_view(sc, self.obj, view)
        self.dir = tempfile.mkdtemp(prefix="npr-bench-eevee-")
        self.n, self.warm = 0, {"CYCLES", "EEVEE"} if args.no_warm else set()

    def render(self, engine: str, quality: str, eevee: dict | None = None) -> tuple[str, float]:
        """Render at a preset, EEVEE's settings replaced by ``eevee`` (a parsed candidate); (png, seconds)."""
        from npr_anatomy_addon.render import eevee as eevee_mod
        from npr_anatomy_addon.render import engine as render

        render.configure_render(self.sc, self.obj, quality, engine, self.look)
        if eevee is not None:
            e = self.sc.eevee
            e.volumetric_tile_size, e.volumetric_samples = eevee["tile"], eevee["slices"]
            e.taa_render_samples, e.use_volumetric_shadows = eevee["taa"], eevee["shadows"]
            if eevee["dist"] is not None:
                e.volumetric_sample_distribution = eevee["dist"]
            eevee_mod.set_range(self.sc, "auto" if eevee["range"] == "own" else eevee["range"])
        own = eevee is not None and eevee["range"] == "own"
        if engine not in self.warm:  # untimed: compiles the shaders
            self._render(quality, engine, own)
            self.warm.add(engine)
        return self._render(quality, engine, own)

    def _render(self, quality, engine, own=False):
        import bpy

        from npr_anatomy_addon.render import engine as render

        self.n += 1
        out = os.path.join(self.dir, f"{self.n:03d}.png")
        t = time.perf_counter()
        if own:  # EEVEE's own range: rendered past render_to_file, which fits the slices to the scan
            render.png_settings(self.sc)
            self.sc.render.filepath = out
            bpy.ops.render.render(write_still=True, scene=self.sc.name)
        else:
            render.render_to_file(self.sc, out, scale=render.render_scale(quality, self.look, engine))
        return out, time.perf_counter() - t

    def reference(self) -> str:
        import shutil

        step = f"_step{self.args.ref_step:g}" if self.args.ref_step else ""
        keep = self.args.ref_cache and os.path.join(
            self.args.ref_cache, f"{self.name.replace(':', '_')}_{self.args.size}_final{step}.png"
        )
        if keep and os.path.exists(keep):
            return keep
        png, _ = self._render_final()
        if keep:
            os.makedirs(self.args.ref_cache, exist_ok=True)
            shutil.copyfile(png, keep)
        return png

    def _render_final(self):
        from npr_anatomy_addon.render import engine as render

        render.configure_render(self.sc, self.obj, "FINAL", "CYCLES", self.look)
        if self.args.ref_step:
            self.sc.cycles.volume_step_rate = self.args.ref_step
        return self._render("FINAL", "CYCLES")


def _score(png: str, ref) -> float:
    img = premultiplied(png)
    mask = (img[..., 3] > 1.0 / 255.0) | (ref[..., 3] > 1.0 / 255.0)
    return psnr(img, ref, mask)


def run_case(name: str, args, settings: list) -> list:
    """Print (and return) one case's rows: Cycles at each quality, then EEVEE at each setting."""
    from npr_anatomy_addon.render import eevee as eevee_mod

    case = Case(name, args)
    ref = premultiplied(case.reference())
    covered = int((ref[..., 3] > 1.0 / 255.0).sum())
    print(f"{name}: {covered} pixels covered by Cycles FINAL", flush=True)
    rows = [{"case": name, "engine": "CYCLES", "setting": "FINAL", "psnr": float("inf"), "png": case.reference()}]
    for label, quality, eevee in settings:
        for engine in ("CYCLES", "EEVEE"):
            if engine == "CYCLES" and eevee is not None:
                continue
            png, t = case.render(engine, quality, eevee)
            e = case.sc.eevee
            row = {"case": name, "engine": engine, "setting": label, "psnr": _score(png, ref), "s": t, "png": png}
            if engine == "EEVEE":
                row.update(
                    tile=e.volumetric_tile_size,
                    slices=e.volumetric_samples,
                    taa=e.taa_render_samples,
                    froxels=eevee_mod.froxels(case.sc),
                    hd=eevee_mod.froxels(case.sc, 1920, 1080),
                )
            rows.append(row)
            _print(row)
    return rows


def _print(row: dict) -> None:
    if row["engine"] == "CYCLES":
        grid = " " * 53
    else:
        grid = (
            f"{row['tile']:>4} {row['slices']:>6} {row['taa']:>4} {row['froxels'] / 1e6:8.3f} "
            f"{row['froxels'] * row['taa'] / 1e6:9.2f} {row['hd'] / 1e6:8.2f}   "
        )
    print(f"  {row['engine']:7} {row['setting']:18} {grid}{row['s']:8.2f} {row['psnr']:8.2f}", flush=True)


def main(argv=None) -> int:
    args = _args(argv)
    from npr_anatomy_addon.look.levels import SHADING_STYLES

    qualities = args.qualities.split(",")
    if args.candidates:
        settings = [(q, q, None) for q in qualities]
        settings += [(c, "DRAFT", parse_candidate(c)) for c in args.candidates.split(",")]
    else:
        settings = [(q, q, None) for q in qualities]
    names = args.cases.split(",") if args.cases else [*CASES, *(f"style:{s}" for s in SHADING_STYLES)]
    names = [n for name in names for n in (LOOKS if name == "looks" else [name])]
    from npr_anatomy_addon.core.errors import NprAnatomyError
    from npr_anatomy_addon.render.eevee import FROXEL_BUDGET

    ref = f"Cycles FINAL at step {args.ref_step:g} voxel" if args.ref_step else "Cycles FINAL"
    print(
        f"{args.size}x{args.size}; reference {ref}; PSNR dB on premultiplied RGBA over the pixels either "
        f"image covers; EEVEE on software GL (its seconds are not a GPU's); live froxel budget "
        f"{FROXEL_BUDGET / 1e6:.1f} M per frame"
    )
    print(
        f"  {'engine':7} {'setting':18} {'tile':>4} {'slices':>6} {'taa':>4} {'Mfroxels':>8} {'x taa (M)':>9} "
        f"{'1080p M':>8}   {'wall s':>8} {'PSNR':>8}"
    )
    sheet = {}
    for name in names:
        try:
            rows = run_case(name, args, settings)
        except FileNotFoundError as e:
            print(f"{name}: skipped, no file at {e}")
            continue
        except NprAnatomyError as e:  # one case that cannot be set up: the others still run
            print(f"{name}: skipped, {e}")
            continue
        if name in args.sheet_cases.split(","):
            sheet[name] = rows
    if args.sheet and sheet:
        write_sheet(args.sheet, sheet)
        print(f"contact sheet: {args.sheet}")
    return 0


def write_sheet(path: str, cases: dict) -> None:
    """One row per case, one column per render (over white), each labelled with its engine, setting and
    PSNR against the first (Cycles FINAL)."""
    from PIL import Image, ImageDraw

    rows = list(cases.values())
    first = Image.open(rows[0][0]["png"])
    # small renders drawn 2x (nearest neighbour: each pixel as rendered), so that their labels fit
    k = 2 if first.width < 192 else 1
    w, h, band = first.width * k, first.height * k, 14
    sheet = Image.new("RGB", (w * max(len(r) for r in rows), (h + band) * len(rows)), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    for j, row in enumerate(rows):
        for i, r in enumerate(row):
            with Image.open(r["png"]) as im:
                tile = Image.new("RGBA", im.size, (255, 255, 255, 255))
                tile.alpha_composite(im.convert("RGBA"))
            sheet.paste(tile.convert("RGB").resize((w, h), Image.Resampling.NEAREST), (i * w, j * (h + band) + band))
            score = "reference" if i == 0 else f"{r['psnr']:.1f} dB"
            text = f"{ENGINE_NAMES[r['engine']]} {r['setting']} {score}"
            draw.text((i * w + 2, j * (h + band) + 1), text if i else f"{r['case']}: {text}", fill=(0, 0, 0))
    # 192 colours, no dithering: the figure in the docs stays small (a third of the full-colour file)
    sheet.quantize(colors=192, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(path, optimize=True)


if __name__ == "__main__":
    sys.exit(main())
