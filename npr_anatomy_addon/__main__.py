# SPDX-License-Identifier: GPL-3.0-or-later
"""Command line: ``python -m npr_anatomy_addon COMMAND ...`` (with the ``bpy`` module).

Inside Blender: blender -b -P npr_anatomy_addon/blender_cli.py -- COMMAND ...

Commands
  render   render illustration config files (TOML, see sample_configs/), optionally for other scans;
           --turntable N frames orbiting the scan, --exr multilayer EXR (beauty, focus, context, a layer
           per level, depth)
  demo     render the demo illustration of a bundled sample scan to a PNG
  gallery  render every style on the bundled CT head into one contact sheet
  batch    render a plan (scans x looks x views) on warm worker processes or a Dask cluster; resumable
  import   import scans into the cache and print what was made (no render); ``--blend`` saves a .blend
  slicer-presets  convert a 3D Slicer volume-rendering presets.xml into look files (one per preset)

Bad input prints one clear line on stderr and exits with status 1; the user's files are not touched.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
import traceback

from .errors import LookError, NprAnatomyError, describe


def _render_args(ren: argparse.ArgumentParser) -> None:
    from .illustration import VIEWS
    from .look import ENGINES, QUALITIES
    from .tissue_classes import MODALITIES

    ren.add_argument("configs", nargs="+", help="config or look files (.toml)")
    ren.add_argument("--scan", action="append", default=[], metavar="PATH",
                     help="render this scan (with its own geometry and default import settings) instead of the "
                          "config's; needed for look files without [scan]; repeatable: one look, many scans")
    ren.add_argument("--labels", action="append", default=[], metavar="PATH",
                     help="the segmentation of the --scan at the same position (a label map file or a folder of "
                          "masks) for looks with label levels; default: the config's [scan] labels for its own scan")
    ren.add_argument("--output", default=None,
                     help="PNG path (one image) or folder (several); default: beside each config")
    ren.add_argument("--size", default=None, help="WxH or N (a square) in pixels (default: the config's [output] "
                     "size)")
    ren.add_argument("--view", default=None, help="view preset (default: the config's [camera] view)",
                     choices=VIEWS)
    ren.add_argument("--turntable", type=int, default=None, metavar="N",
                     help="render N frames orbiting the scan (NAME_0001.png ...) and an animated GIF preview "
                          "(default: the config's [output] turntable)")
    ren.add_argument("--exr", action="store_true",
                     help="also write a multilayer EXR (beauty, focus, context, one layer per level, depth) "
                          "beside each PNG")
    ren.add_argument("--svg", action="store_true",
                     help="also write the line art beside each PNG: a layered SVG of each level's regions and "
                          "outlines (NAME.svg)")
    ren.add_argument("--modality", choices=MODALITIES, default=None,
                     help="what the --scan scans are (default: AUTO, from the DICOM tag or Hounsfield units); "
                          "looks made for one modality check it")
    ren.add_argument("--engine", choices=ENGINES, default=None, help="render engine (default: the look's)")
    ren.add_argument("--quality", choices=QUALITIES, default=None, help="render quality (default: the look's)")
    ren.add_argument("--device", choices=("CPU", "GPU"), default=None,
                     help="Cycles device: CPU, or GPU (the first GPU back end Cycles finds: OptiX, CUDA, HIP, "
                          "Metal, oneAPI); default: Blender's setting")
    ren.add_argument("--allow-outside-files", action="store_true",
                     help="let the looks use images outside their own folders (off: such a look is refused)")
    ren.add_argument("--keep-going", action="store_true", help="continue past failures, report them at the end")
    ren.add_argument("--cache-dir", default=None)


def _parser():
    from .look import QUALITIES
    from .samples import SAMPLES

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="print the traceback of a failure, not only its message")
    common.add_argument("--memory-limit", type=float, default=0.0, metavar="GB",
                        help="most memory an import may need (default 0: three quarters of this machine's)")
    ap = argparse.ArgumentParser(prog="python -m npr_anatomy_addon", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    _render_args(sub.add_parser("render", parents=[common],
                                help="render config files; --scan applies each look to other scans"))
    demo = sub.add_parser("demo", parents=[common], help="render the demo illustration from a bundled sample scan")
    demo.add_argument("--sample", choices=sorted(SAMPLES), default="CT_HEAD")
    demo.add_argument("--output", default="demo/ct_head.png", help="PNG to write (default: %(default)s)")
    demo.add_argument("--size", default="512", help="WxH or N (a square) in pixels (default: %(default)s)")
    demo.add_argument("--quality", choices=QUALITIES, default="FINAL")
    demo.add_argument("--cache-dir", default=None, help="where the .vdb cache goes (default: per-user cache)")
    gal = sub.add_parser("gallery", parents=[common], help="render every style into one contact sheet PNG")
    gal.add_argument("--output", default="demo/gallery.png")
    gal.add_argument("--size", default="320", help="pixels per panel: N or NxN (the panels are square)")
    gal.add_argument("--engine", choices=("CYCLES", "EEVEE"), default="CYCLES")
    gal.add_argument("--quality", choices=QUALITIES, default="FINAL")
    gal.add_argument("--sample", choices=sorted(SAMPLES), default="CT_HEAD")
    gal.add_argument("--cache-dir", default=None)
    gal.add_argument("--filters", action="store_true",
                     help="the 3D-filter (fig. 25) and image-space effects sheet instead of the styles")
    gal.add_argument("--labels", action="store_true",
                     help="label levels, hidden labels, ghosting and a cutaway on the abdomen CT and its segmentation "
                          "from --shared-data")
    gal.add_argument("--styles2", action="store_true",
                     help="lit spheres, enhancement, depth cueing and width-controlled contours on the CT head and "
                          "the skull-stripped MRI from --shared-data")
    gal.add_argument("--modalities", action="store_true",
                     help="the looks per kind of scan (CT head, CT abdomen, industrial CT, MRI brain), each on a "
                          "real scan of its kind from --shared-data")
    gal.add_argument("--shared-data", default=os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__)))), "shared", "data"), help="folder of the project's shared scans")
    bat = sub.add_parser("batch", parents=[common], help="render a plan of scans x looks x views on warm workers "
                         "(this machine's processes, or a Dask cluster with --scheduler)")
    bat.add_argument("plan", help="plan file (.toml, or .csv with scan,look,view columns)")
    bat.add_argument("--workers", type=int, default=None, help="local worker processes (default: the plan's, "
                     "else one per CPU core)")
    bat.add_argument("--scheduler", default=None, metavar="ADDRESS",
                     help="run on a Dask cluster: the scheduler's address, e.g. tcp://host:8786")
    bat.add_argument("--output", default=None, help="folder for the images (default: the plan's output)")
    bat.add_argument("--retries", type=int, default=None, help="times a failed job is tried again (default 1)")
    bat.add_argument("--no-progress", action="store_true", help="no progress bar")
    bat.add_argument("--cache-dir", default=None)
    imp = sub.add_parser("import", parents=[common], help="import scans into the cache; print a summary per scan")
    imp.add_argument("scans", nargs="+", help="scan files or DICOM folders")
    imp.add_argument("--orientation", default="", help="override the file's axes, e.g. LPI")
    imp.add_argument("--series-id", default="", help="DICOM series to read (default: the largest)")
    imp.add_argument("--scale", type=float, default=0.001, help="Blender units per mm (default 0.001)")
    imp.add_argument("--labels", action="append", default=[], metavar="PATH",
                     help="the segmentation of the scan at the same position (a label map file or a folder of masks)")
    imp.add_argument("--cache-dir", default=None)
    imp.add_argument("--blend", default=None, help="also save a .blend with the imported objects")
    sp = sub.add_parser("slicer-presets", parents=[common],
                        help="convert a 3D Slicer volume-rendering presets.xml into look files (one per preset)")
    sp.add_argument("presets", help="the presets file (Slicer: VolumeRendering/presets.xml, or your own)")
    sp.add_argument("--output", default="slicer_looks", help="folder for the look files (default: %(default)s)")
    return ap


def _memory_limit(args: argparse.Namespace) -> float:
    if not 0 <= args.memory_limit < 1e6:
        raise NprAnatomyError(f"--memory-limit {args.memory_limit:g}: expected gigabytes, 0 for automatic")
    return args.memory_limit * 1e9


def _fail(msg: str) -> int:
    print(f"npr_anatomy: error: {msg}", file=sys.stderr)
    return 1


def _check_output(path: str):
    from .outputs import check_writable

    check_writable(path)


def cmd_demo(args: argparse.Namespace) -> int:
    import bpy

    from . import camera as camera_mod
    from . import pipeline, scan_object
    from . import render as render_mod
    from .import_settings import ImportSettings
    from .samples import SAMPLES

    size = _size(args.size)
    _check_output(args.output)
    sample = SAMPLES[args.sample]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    t0 = time.perf_counter()
    prepared = pipeline.prepare_volume(sample.path, ImportSettings(modality=sample.modality),
                                       args.cache_dir, pipeline.Progress(_print_progress),
                                       memory_limit=_memory_limit(args))
    obj = scan_object.create_scan_object(prepared, sc.collection)
    sc.render.resolution_x, sc.render.resolution_y = size
    render_mod.configure_render(sc, obj, args.quality)
    camera_mod.frame_camera(sc, obj, "ANTERIOR")
    t1 = time.perf_counter()
    render_mod.render_to_file(sc, os.path.abspath(args.output), scale=render_mod.render_scale(args.quality))
    print(f"wrote {args.output} ({size[0]}x{size[1]}; import {t1 - t0:.1f} s, "
          f"render {time.perf_counter() - t1:.1f} s)")
    return 0


_last_progress = [None]


def _print_progress(fraction, message):
    """One line per stage (and the end), so logs stay readable."""
    if message != _last_progress[0] or fraction >= 1.0:
        _last_progress[0] = message
        print(f"  {fraction * 100:5.1f}%  {message}", flush=True)


def _size(text: str) -> tuple:
    """(width, height) of ``--size N`` or ``--size WxH`` (the settings' one parser)."""
    from .siblings import kinds

    try:
        return tuple(kinds.parse_image_size(f"--size {text!r}", text))
    except LookError as exc:
        raise NprAnatomyError(str(exc)) from None


def _jobs(args: argparse.Namespace) -> list:
    """(config, illustration, scan, import settings, output PNG) per image. A config's own
    ``[scan.import]`` applies to its own ``[scan].path`` only: any other scan is read with its own
    geometry and the default import settings."""
    from . import config
    from .import_settings import ImportSettings

    if len(args.labels) > len(args.scan):
        raise NprAnatomyError(f"--labels: {len(args.labels)} given for {len(args.scan)} --scan: each --labels belongs "
                              "to the --scan at the same position")
    jobs = []
    for cfg in args.configs:
        ill = config.load(cfg, need_scan=not args.scan, allow_outside=args.allow_outside_files)
        for k, scan in enumerate(args.scan or [ill.scan]):
            scan = os.path.abspath(scan)
            own = bool(ill.scan) and os.path.normpath(scan) == os.path.normpath(ill.scan)
            imp = ill.import_settings if own else ImportSettings(modality=args.modality or "AUTO")
            labels = os.path.abspath(args.labels[k]) if k < len(args.labels) else ill.labels if own else ""
            if labels != ill.labels:
                ill = dataclasses.replace(ill, labels=labels)
            jobs.append([cfg, ill, scan, imp])
    for job in jobs:
        cfg, scan = job[0], job[2]
        stem = os.path.splitext(os.path.basename(cfg))[0]
        if args.scan:
            stem += "-" + os.path.basename(scan.rstrip("/\\")).split(".")[0]
        if args.output and (len(jobs) == 1 and args.output.lower().endswith(".png")):
            out = args.output
        else:
            out = os.path.join(args.output or os.path.dirname(os.path.abspath(cfg)), stem + ".png")
        _check_output(out)
        job.append(out)
    return jobs


def _as_asked(args: argparse.Namespace, ill, scan: str, imp) -> object:
    """The illustration as this run makes it (command-line options over the config): what the
    image records."""
    from . import illustration

    output, look, camera = ill.output, ill.look, ill.camera
    svg = getattr(args, "svg", False)
    if args.size or args.exr or svg or args.turntable is not None:
        output = dataclasses.replace(
            output, size=list(_size(args.size) if args.size else output.size), exr=output.exr or args.exr,
            svg=output.svg or svg, turntable=output.turntable if args.turntable is None else args.turntable).validate()
    if args.engine or args.quality:
        look = dataclasses.replace(look, render=dataclasses.replace(
            look.render, engine=args.engine or look.render.engine, quality=args.quality or look.render.quality))
    if args.view:
        camera = dataclasses.replace(camera, view=args.view)
    return illustration.Illustration(scan, imp, look, camera, output, labels=ill.labels)


def _render_job(args: argparse.Namespace, cfg: str, ill, scan: str, imp, out: str) -> list:
    import bpy

    from . import outputs, pipeline, render, scan_object

    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    prepared = pipeline.prepare_volume(scan, imp, args.cache_dir, memory_limit=_memory_limit(args), labels=ill.labels)
    for w in prepared.warnings:
        print(f"warning: {w}", file=sys.stderr, flush=True)
    made = _as_asked(args, ill, scan, imp)
    from .look import modality_note

    note = modality_note(made.look, prepared.meta, scan)
    if note:
        print(f"note: {note}", file=sys.stderr, flush=True)
    try:
        obj = scan_object.create_scan_object(prepared, sc.collection, look=made.look, validated=True)
        if args.device:
            render.use_device(sc, args.device)
        return outputs.render_outputs(sc, obj, made, out, progress=_frame_progress)
    except LookError as exc:   # a look that cannot be applied here (a light object it names is not in the scene)
        raise LookError(f"{cfg}: {exc}") from None


def cmd_render(args: argparse.Namespace) -> int:
    if args.size:
        _size(args.size)
    if args.turntable is not None and not 0 <= args.turntable <= 3600:
        raise NprAnatomyError(f"--turntable {args.turntable}: expected 0 to 3600 frames")
    jobs = _jobs(args)
    failures = []
    t_all = time.perf_counter()
    for n, (cfg, ill, scan, imp, out) in enumerate(jobs, 1):
        t = time.perf_counter()
        try:
            written = _render_job(args, cfg, ill, scan, imp, out)
        except NprAnatomyError as exc:
            if not args.keep_going:
                raise
            failures.append(f"{cfg} x {scan}: {exc}")
            print(f"[{n}/{len(jobs)}] FAILED {cfg} x {scan}: {exc}", file=sys.stderr, flush=True)
            continue
        more = f" + {len(written) - 1} more file(s)" if len(written) > 1 else ""
        print(f"[{n}/{len(jobs)}] {written[0]}{more} ({os.path.basename(cfg)} x "
              f"{os.path.basename(scan.rstrip('/'))}, {time.perf_counter() - t:.1f} s)", flush=True)
    print(f"rendered {len(jobs) - len(failures)} of {len(jobs)} images in {time.perf_counter() - t_all:.1f} s"
          + (f"; {len(failures)} failed" if failures else ""))
    return 1 if failures else 0


def _frame_progress(done, total, path):
    if total > 1:
        print(f"    frame {done}/{total}: {path}", flush=True)


def cmd_gallery(args: argparse.Namespace) -> int:
    from .gallery import (
        render_filter_gallery,
        render_gallery,
        render_label_gallery,
        render_modality_gallery,
        render_styles2_gallery,
    )

    w, h = _size(args.size)
    if w != h:
        raise NprAnatomyError(f"--size {args.size}: the gallery's panels are square: give one number, e.g. --size {w}")
    args.size = w
    _check_output(args.output)
    if args.labels:
        render_label_gallery(args.output, args.size, args.engine, args.quality, args.shared_data, args.cache_dir)
    elif args.styles2:
        render_styles2_gallery(args.output, args.size, args.engine, args.quality, args.shared_data, args.cache_dir)
    elif args.modalities:
        render_modality_gallery(args.output, args.size, args.engine, args.quality, args.shared_data, args.cache_dir)
    else:
        (render_filter_gallery if args.filters else render_gallery)(args.output, args.size, args.engine,
                                                                    args.quality, args.sample, args.cache_dir)
    print(f"wrote {args.output}")
    return 0


def cmd_batch(args: argparse.Namespace) -> int:
    from . import batch, batch_plan

    plan = batch_plan.load(args.plan, args.output)
    if args.retries is not None:
        if not 0 <= args.retries <= 10:
            raise NprAnatomyError(f"--retries {args.retries}: expected 0 to 10")
        plan.retries = args.retries
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise NprAnatomyError(f"--workers {args.workers}: expected 1 to 256")
    if args.debug:   # the workers inherit it: a failed job's summary entry holds its traceback
        os.environ["NPR_ANATOMY_DEBUG"] = "1"
    summary = batch.run(plan, workers=args.workers, scheduler=args.scheduler, cache_dir=args.cache_dir,
                        memory_limit=_memory_limit(args), progress=not args.no_progress)
    for r in summary["results"]:
        for w in r.get("warnings", []):
            print(f"warning: {r['name']}: {w}", file=sys.stderr)
        if r["status"] == "failed":
            print(f"FAILED {r['name']}: {r['error']}", file=sys.stderr)
    done = sum(r["status"] == "done" for r in summary["results"])
    print(f"batch: {done} rendered, {summary['skipped']} already there, {summary['failed']} failed, "
          f"{summary['seconds']:.1f} s on {summary['workers']} worker(s); summary and contact sheet in {plan.output}")
    return 1 if summary["failed"] else 0


def cmd_import(args: argparse.Namespace) -> int:
    import bpy

    from . import pipeline, scan_object
    from .import_settings import ImportSettings

    settings = ImportSettings(orientation=args.orientation, series_id=args.series_id, scale=args.scale)
    settings.validate()
    if args.blend:
        _check_output(args.blend)
        bpy.ops.wm.read_factory_settings(use_empty=True)
    if len(args.labels) > len(args.scans):
        raise NprAnatomyError(f"--labels: {len(args.labels)} given for {len(args.scans)} scans: each --labels "
                              "belongs to the scan at the same position")
    for k, path in enumerate(args.scans):
        t = time.perf_counter()
        prepared = pipeline.prepare_volume(path, settings, args.cache_dir, memory_limit=_memory_limit(args),
                                           labels=args.labels[k] if k < len(args.labels) else "")
        m = prepared.meta
        for w in prepared.warnings:
            print(f"warning: {w}", file=sys.stderr)
        print(f"{path}: {'x'.join(map(str, m['size']))} voxels, spacing {m['spacing']} mm, "
              f"{m['mapping']['mode']} {m['mapping']['low']:g}..{m['mapping']['high']:g} "
              f"-> {prepared.vdb_path} ({'cache' if prepared.from_cache else f'{time.perf_counter() - t:.1f} s'})")
        if args.blend:
            scan_object.create_scan_object(prepared, bpy.context.scene.collection)
    if args.blend:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.blend))
    return 0


def cmd_slicer_presets(args: argparse.Namespace) -> int:
    from .slicer_presets import convert

    for path in convert(args.presets, args.output, note=lambda line: print(f"note: {line}", file=sys.stderr)):
        print(path)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run one command; every failure becomes one line on stderr and exit status 1 (the traceback
    too with ``--debug``)."""
    args = _parser().parse_args(argv)
    try:
        return {"render": cmd_render, "demo": cmd_demo, "gallery": cmd_gallery, "batch": cmd_batch,
                "import": cmd_import, "slicer-presets": cmd_slicer_presets}[args.command](args)
    except KeyboardInterrupt:
        return _fail("interrupted")
    except Exception as exc:   # noqa: BLE001 - the one place every failure is turned into a message
        if args.debug:
            traceback.print_exc()
        return _fail(describe(exc, hint="" if args.debug else "run again with --debug for the details"))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
