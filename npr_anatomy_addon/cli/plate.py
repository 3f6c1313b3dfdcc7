# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``plate`` command: one to four views of a look on a page (``outputs.plate``), with ``render``'s
scan options. Its arguments are pure (``--help`` without Blender); the command imports Blender."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from typing import Any, Callable

from ..core.errors import NprAnatomyError
from ..core.files import check_writable
from ..io.import_settings import ImportSettings
from ..look.illustration import VIEWS
from ..outputs import plate as plate_out


def plate_args(sub: Any, common: argparse.ArgumentParser, scan_args: Callable) -> None:
    """``plate``: its own options, and ``scan_args`` (``render``'s scan and engine options)."""
    pl = sub.add_parser(
        "plate",
        parents=[common],
        help="one to four views of a look laid out on a page: an SVG in millimetres, a PNG at the dpi and a PDF",
    )
    pl.add_argument("look", help="look or config file (.toml)")
    scan_args(pl)
    pl.add_argument(
        "--views",
        default="ANTERIOR,LEFT",
        help=f"1 to 4 comma-separated view presets of {', '.join(VIEWS)} (default: %(default)s)",
    )
    pl.add_argument(
        "--paper",
        default="A4",
        type=str.upper,
        choices=tuple(plate_out.PAPERS),
        help="paper size (default: %(default)s)",
    )
    pl.add_argument(
        "--orientation",
        default="portrait",
        choices=plate_out.ORIENTATIONS,
        help="the page's orientation (default: %(default)s)",
    )
    pl.add_argument(
        "--dpi", type=float, default=300.0, help="print resolution of the views and the PNG (default: %(default)g)"
    )
    pl.add_argument(
        "--output", default="plate.svg", help="the plate's SVG (its PNG and PDF go beside it; default: %(default)s)"
    )


def _views(text: str) -> list:
    views = [v.strip().upper() for v in text.split(",") if v.strip()]
    bad = [v for v in views if v not in VIEWS]
    if bad or not 1 <= len(views) <= plate_out.MAX_VIEWS:
        raise NprAnatomyError(
            f"--views {text!r}: expected 1 to {plate_out.MAX_VIEWS} of {', '.join(VIEWS)}, comma-separated"
        )
    return views


def _illustration(args: argparse.Namespace, ill: Any) -> tuple:
    """(the illustration as asked, its label map) for the --scan (or the config's own scan)."""
    scan = os.path.abspath(args.scan[0]) if args.scan else ill.scan
    if not scan:
        raise NprAnatomyError(f"{args.look}: a look file without [scan]: give --scan SCAN")
    own = bool(ill.scan) and os.path.normpath(scan) == os.path.normpath(ill.scan)
    imp = (
        ill.import_settings
        if own
        else ImportSettings(modality=args.modality or "AUTO", orientation=args.axes).validate()
    )
    labels = os.path.abspath(args.labels[0]) if args.labels else ill.labels if own else ""
    look = ill.look
    if args.engine or args.quality:
        look = dataclasses.replace(
            look,
            render=dataclasses.replace(
                look.render, engine=args.engine or look.render.engine, quality=args.quality or look.render.quality
            ),
        )
    output = ill.output
    if args.name_structures:
        output = dataclasses.replace(output, labels=dataclasses.replace(output.labels, enabled=True))
    return dataclasses.replace(ill, scan=scan, import_settings=imp, look=look, output=output, labels=labels), labels


def cmd_plate(args: argparse.Namespace) -> int:
    # the render stages import Blender: only the command needs them
    from .. import api

    views = _views(args.views)
    if not 10 <= args.dpi <= 2400:
        raise NprAnatomyError(f"--dpi {args.dpi:g}: expected 10 to 2400")
    check_writable(os.path.abspath(args.output))
    plate_out.check(len(views), args.output, args.paper, args.orientation)
    ill, labels = _illustration(args, api.load_look(args.look, allow_outside=args.allow_outside_files))
    warnings: list = []
    obj = api.import_scan(
        ill.scan,
        ill.import_settings,
        labels=labels,
        look=ill.look,
        cache_dir=args.cache_dir,
        memory_limit=args.memory_limit * 1e9,
        warnings=warnings,
        validated=True,
    )
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr, flush=True)
    scan_name = os.path.basename(ill.scan.rstrip("/\\"))
    caption = (
        f"{os.path.splitext(os.path.basename(args.look))[0]} on {scan_name}: {', '.join(v.capitalize() for v in views)}"
    )
    job = plate_out.PlateJob(ill, views, os.path.abspath(args.output), args.paper, args.orientation, args.dpi, caption)
    written = plate_out.render_plate(
        obj.users_scene[0], obj, job, progress=lambda k, n, what: print(f"  [{k}/{n}] {what}", flush=True)
    )
    for path in written:
        print(f"wrote {path}")
    return 0
