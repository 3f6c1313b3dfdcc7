# SPDX-License-Identifier: GPL-3.0-or-later
"""The command line's commands: each ``cmd_*`` runs one parsed command and returns the exit status.
They import Blender (through the render stages)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time

import bpy

from .. import api
from ..batch import plan as batch_plan
from ..core import names
from ..core.errors import LookError, NprAnatomyError
from ..core.files import check_writable
from ..io.import_settings import ImportSettings
from ..io.samples import SAMPLE_CONFIGS, SAMPLES
from ..look import config_files as config
from ..look import illustration
from ..look.placement import modality_note
from ..look.slicer_presets import convert
from ..outputs.contact_sheet import side_by_side
from ..outputs.gallery import (
    render_filter_gallery,
    render_gallery,
    render_label_gallery,
    render_modality_gallery,
    render_styles2_gallery,
)
from ..scene import scan_object
from ..siblings import kinds
from . import plate


def _memory_limit(args: argparse.Namespace) -> float:
    if not 0 <= args.memory_limit < 1e6:
        raise NprAnatomyError(f"--memory-limit {args.memory_limit:g}: expected gigabytes, 0 for automatic")
    return args.memory_limit * 1e9


def _check_output(path: str):
    check_writable(path)


def cmd_demo(args: argparse.Namespace) -> int:
    """The demo: a shipped look on a bundled sample, framed, from each view side by side in one PNG."""
    size = _size(args.size)
    views = [v.strip().upper() for v in args.views.split(",") if v.strip()]
    if not views or any(v not in illustration.VIEWS for v in views):
        raise NprAnatomyError(f"--views {args.views!r}: expected view presets of {', '.join(illustration.VIEWS)}")
    _check_output(args.output)
    sample = SAMPLES[args.sample]
    look_file = args.look if args.look.endswith(".toml") else os.path.join(SAMPLE_CONFIGS, args.look + ".toml")
    ill = config.load(look_file, need_scan=False)
    look = dataclasses.replace(ill.look, render=dataclasses.replace(ill.look.render, quality=args.quality))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t0 = time.perf_counter()
    imp = ImportSettings(modality=sample.modality)
    obj = api.import_scan(
        sample.path,
        imp,
        look=look,
        cache_dir=args.cache_dir,
        memory_limit=_memory_limit(args),
        progress=_print_progress,
        validated=True,
    )
    t1 = time.perf_counter()
    output = dataclasses.replace(ill.output, size=list(size), turntable=0).validate()
    with tempfile.TemporaryDirectory(prefix="npr-demo-") as tmp:
        tiles = [
            api.render(
                obj,
                os.path.join(tmp, f"{v.lower()}.png"),
                illustration.Illustration(sample.path, imp, look, dataclasses.replace(ill.camera, view=v), output),
                reuse=k > 0,
            )[0]
            for k, v in enumerate(views)
        ]
        side_by_side(tiles, os.path.abspath(args.output))
    print(
        f"wrote {args.output} ({os.path.basename(look_file)}, {', '.join(views)}, {size[0]}x{size[1]} each; "
        f"import {t1 - t0:.1f} s, render {time.perf_counter() - t1:.1f} s)"
    )
    return 0


_last_progress = [None]


def _print_progress(fraction, message):
    """One line per stage (and the end), so logs stay readable."""
    if message != _last_progress[0] or fraction >= 1.0:
        _last_progress[0] = message
        print(f"  {fraction * 100:5.1f}%  {message}", flush=True)


def _size(text: str) -> tuple:
    """(width, height) of ``--size N`` or ``--size WxH`` (the settings' one parser)."""
    try:
        return tuple(kinds.parse_image_size(f"--size {text!r}", text))
    except LookError as exc:
        raise NprAnatomyError(str(exc)) from None


def scan_jobs(args: argparse.Namespace) -> list:
    """[config, illustration, scan, import settings] per config and scan (``parser.scan_options``). A
    config's own ``[scan.import]`` applies to its own ``[scan].path`` only: any other scan is read with
    its own geometry and the default import settings."""
    if len(args.labels) > len(args.scan):
        raise NprAnatomyError(
            f"--labels: {len(args.labels)} given for {len(args.scan)} --scan: each --labels belongs "
            "to the --scan at the same position"
        )
    jobs = []
    for cfg in args.configs:
        ill = config.load(cfg, need_scan=not args.scan, allow_outside=args.allow_outside_files)
        for k, scan in enumerate(args.scan or [ill.scan]):
            scan = os.path.abspath(scan)
            own = bool(ill.scan) and os.path.normpath(scan) == os.path.normpath(ill.scan)
            imp = (
                ill.import_settings
                if own
                else ImportSettings(modality=args.modality or "AUTO", orientation=args.axes).validate()
            )
            labels = os.path.abspath(args.labels[k]) if k < len(args.labels) else ill.labels if own else ""
            if labels != ill.labels:
                ill = dataclasses.replace(ill, labels=labels)
            jobs.append([cfg, ill, scan, imp])
    return jobs


def _jobs(args: argparse.Namespace) -> list:
    """(config, illustration, scan, import settings, output PNG) per image (``scan_jobs``)."""
    jobs = scan_jobs(args)
    scans = names.unique_stems([job[2] for job in jobs])  # two patients' CT.nii.gz: two PNGs
    for job in jobs:
        cfg, scan = job[0], job[2]
        stem = os.path.splitext(os.path.basename(cfg))[0]
        if args.scan:
            stem += "-" + scans[scan]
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
    output, look, camera = ill.output, ill.look, ill.camera
    svg = getattr(args, "svg", False)
    named = getattr(args, "name_structures", False)
    if args.size or args.exr or svg or named or args.turntable is not None:
        labels = dataclasses.replace(output.labels, enabled=True) if named else output.labels
        output = dataclasses.replace(
            output,
            size=list(_size(args.size) if args.size else output.size),
            exr=output.exr or args.exr,
            svg=output.svg or svg,
            labels=labels,
            turntable=output.turntable if args.turntable is None else args.turntable,
        ).validate()
    if args.engine or args.quality:
        look = dataclasses.replace(
            look,
            render=dataclasses.replace(
                look.render, engine=args.engine or look.render.engine, quality=args.quality or look.render.quality
            ),
        )
    if args.view:
        camera = dataclasses.replace(camera, view=args.view)
    return illustration.Illustration(scan, imp, look, camera, output, labels=ill.labels)


def import_for(args: argparse.Namespace, ill, scan: str, imp):
    """A fresh, empty file with ``scan`` imported for the illustration ``ill`` (its look and labels);
    the import's warnings, and a look's note on the scan's modality, printed. The scan object."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    warnings: list = []
    obj = api.import_scan(
        scan,
        imp,
        labels=ill.labels,
        look=ill.look,
        cache_dir=args.cache_dir,
        memory_limit=_memory_limit(args),
        warnings=warnings,
        validated=True,
    )
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr, flush=True)
    note = modality_note(ill.look, scan_object.scan_info(obj).meta, scan)
    if note:
        print(f"note: {note}", file=sys.stderr, flush=True)
    return obj


def _render_job(args: argparse.Namespace, cfg: str, ill, scan: str, imp, out: str) -> list:
    made = _as_asked(args, ill, scan, imp)
    try:
        obj = import_for(args, made, scan, imp)
        return api.render(obj, out, made, device=args.device, progress=_frame_progress)
    except LookError as exc:  # a look that cannot be applied here (a light object it names is not in the scene)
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
        print(
            f"[{n}/{len(jobs)}] {written[0]}{more} ({os.path.basename(cfg)} x "
            f"{os.path.basename(scan.rstrip('/'))}, {time.perf_counter() - t:.1f} s)",
            flush=True,
        )
    print(
        f"rendered {len(jobs) - len(failures)} of {len(jobs)} images in {time.perf_counter() - t_all:.1f} s"
        + (f"; {len(failures)} failed" if failures else "")
    )
    return 1 if failures else 0


def _frame_progress(done, total, path):
    if total > 1:
        print(f"    frame {done}/{total}: {path}", flush=True)


def cmd_gallery(args: argparse.Namespace) -> int:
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
        (render_filter_gallery if args.filters else render_gallery)(
            args.output, args.size, args.engine, args.quality, args.sample, args.cache_dir
        )
    print(f"wrote {args.output}")
    return 0


def cmd_batch(args: argparse.Namespace) -> int:
    plan = batch_plan.load_plan(args.plan, args.output)
    if args.retries is not None:
        if not 0 <= args.retries <= 10:
            raise NprAnatomyError(f"--retries {args.retries}: expected 0 to 10")
        plan.retries = args.retries
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise NprAnatomyError(f"--workers {args.workers}: expected 1 to 256")
    if args.debug:  # the workers inherit it: a failed job's summary entry holds its traceback
        os.environ["NPR_ANATOMY_DEBUG"] = "1"
    summary = api.batch(
        plan,
        workers=args.workers,
        scheduler=args.scheduler,
        cache_dir=args.cache_dir,
        memory_limit=_memory_limit(args),
        progress=not args.no_progress,
    )
    for r in summary["results"]:
        for w in r.get("warnings", []):
            print(f"warning: {r['name']}: {w}", file=sys.stderr)
        if r["status"] == "failed":
            print(f"FAILED {r['name']}: {r['error']}", file=sys.stderr)
    done = sum(r["status"] == "done" for r in summary["results"])
    print(
        f"batch: {done} rendered, {summary['skipped']} already there, {summary['failed']} failed, "
        f"{summary['seconds']:.1f} s on {summary['workers']} worker(s); summary and contact sheet in {plan.output}"
    )
    return 1 if summary["failed"] else 0


def cmd_import(args: argparse.Namespace) -> int:
    settings = ImportSettings(orientation=args.orientation, series_id=args.series_id, scale=args.scale)
    settings.validate()
    if args.blend:
        _check_output(args.blend)
        bpy.ops.wm.read_factory_settings(use_empty=True)
    if len(args.labels) > len(args.scans):
        raise NprAnatomyError(
            f"--labels: {len(args.labels)} given for {len(args.scans)} scans: each --labels "
            "belongs to the scan at the same position"
        )
    for k, path in enumerate(args.scans):
        t = time.perf_counter()
        prepared = api.prepare_scan(
            path,
            settings,
            cache_dir=args.cache_dir,
            memory_limit=_memory_limit(args),
            labels=args.labels[k] if k < len(args.labels) else "",
        )
        m = prepared.meta
        for w in prepared.warnings:
            print(f"warning: {w}", file=sys.stderr)
        print(
            f"{path}: {'x'.join(map(str, m['size']))} voxels, spacing {m['spacing']} mm, "
            f"{m['mapping']['mode']} {m['mapping']['low']:g}..{m['mapping']['high']:g} "
            f"-> {prepared.vdb_path} ({'cache' if prepared.from_cache else f'{time.perf_counter() - t:.1f} s'})"
        )
        if args.blend:
            api.add_scan(prepared)
    if args.blend:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.blend))
    return 0


def cmd_slicer_presets(args: argparse.Namespace) -> int:
    for path in convert(args.presets, args.output, note=lambda line: print(f"note: {line}", file=sys.stderr)):
        print(path)
    return 0


COMMANDS = {
    "render": cmd_render,
    "demo": cmd_demo,
    "gallery": cmd_gallery,
    "batch": cmd_batch,
    "import": cmd_import,
    "slicer-presets": cmd_slicer_presets,
    "plate": plate.cmd_plate,
}
