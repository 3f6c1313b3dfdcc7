# SPDX-License-Identifier: GPL-3.0-or-later
"""The command line's arguments: one parser, a sub-parser per command. Pure (no Blender): ``--help``
and mistyped options answer at once."""

from __future__ import annotations

import argparse
import os
from typing import Any

from ..io.samples import SAMPLES
from ..io.tissue_classes import MODALITIES
from ..look.illustration import VIEWS
from ..look.model import ENGINES, QUALITIES
from . import plate

DESCRIPTION = """Non-photorealistic illustrations of CT/MRI scans, with the bpy module.

Inside Blender: blender -b -P npr_anatomy_addon/blender_cli.py -- COMMAND ...

Commands
  render   render illustration config files (TOML, see sample_configs/), optionally for other scans;
           --turntable N frames orbiting the scan, --exr multilayer EXR (beauty, focus, context, a layer
           per level, depth)
  demo     render the demo illustration of a bundled sample scan to a PNG
  gallery  render every style on the bundled CT head into one contact sheet
  batch    render a plan (scans x looks x views) on warm worker processes or a Dask cluster; resumable
  import   import scans into the cache and print what was made (no render); ``--blend`` saves a .blend
  plate    one to four views of a look on a page (A4, A3, Letter): an SVG in millimetres, a PNG at the
           dpi and a PDF
  slicer-presets  convert a 3D Slicer volume-rendering presets.xml into look files (one per preset)
  export-mesh  write the surfaces a look shows on a scan as meshes in millimetres (glTF binary, STL, OBJ)

Bad input prints one clear line on stderr and exits with status 1; the user's files are not touched.
"""
# the project's shared scans, beside the repository (galleries of real scans)
SHARED_DATA = os.path.join(
    os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))), "shared", "data"
)


def scan_options(p: argparse.ArgumentParser) -> None:
    """The options that say which scan a look is applied to, and how it is read (``render`` and the
    commands that take a look and a scan the way it does)."""
    p.add_argument(
        "--scan",
        action="append",
        default=[],
        metavar="PATH",
        help="render this scan (with its own geometry and default import settings) instead of the "
        "config's; needed for look files without [scan]; repeatable: one look, many scans",
    )
    p.add_argument(
        "--labels",
        action="append",
        default=[],
        metavar="PATH",
        help="the segmentation of the --scan at the same position (a label map file or a folder of "
        "masks) for looks with label levels; default: the config's [scan] labels for its own scan",
    )
    p.add_argument(
        "--modality",
        choices=MODALITIES,
        default=None,
        help="what the --scan scans are (default: AUTO, from the DICOM tag or Hounsfield units); "
        "looks made for one modality check it",
    )
    p.add_argument(
        "--axes",
        default="",
        metavar="CODE",
        help="the --scan scans' axes where their header is wrong, e.g. LPI (index x to the patient's "
        "left, y to posterior, z to inferior); default: from the file",
    )
    p.add_argument(
        "--allow-outside-files",
        action="store_true",
        help="let the looks use images outside their own folders (off: such a look is refused)",
    )
    p.add_argument("--cache-dir", default=None)


def engine_options(p: argparse.ArgumentParser) -> None:
    """The engine, quality and device of every command that renders."""
    p.add_argument("--engine", choices=ENGINES, default=None, help="render engine (default: the look's)")
    p.add_argument("--quality", choices=QUALITIES, default=None, help="render quality (default: the look's)")
    p.add_argument(
        "--device",
        choices=("CPU", "GPU"),
        default=None,
        help="Cycles device: CPU, or GPU (the first GPU back end Cycles finds: OptiX, CUDA, HIP, "
        "Metal, oneAPI); default: Blender's setting",
    )


def _name_structures(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--name-structures",
        action="store_true",
        help="also name the visible structures in columns beside the subject, with leader lines, "
        "in the PNG and the SVG (the config's [output.labels])",
    )


def scan_args(p: argparse.ArgumentParser) -> None:
    """The scan and engine options of every command that renders a look on a scan (``render``, ``plate``)."""
    scan_options(p)
    _name_structures(p)
    engine_options(p)


def _render_args(ren: argparse.ArgumentParser) -> None:
    """``render``: what to render, the files it writes, how (in this order in ``--help``)."""
    _render_inputs(ren)
    _render_files(ren)
    _render_how(ren)


def _render_inputs(ren: argparse.ArgumentParser) -> None:
    """The configs or looks, and the scans and segmentations they are rendered on (``scan_options``)."""
    ren.add_argument("configs", nargs="+", help="config or look files (.toml)")
    scan_options(ren)


def _render_files(ren: argparse.ArgumentParser) -> None:
    """Where the pictures go, their size and view, and the files beside them."""
    ren.add_argument(
        "--output", default=None, help="PNG path (one image) or folder (several); default: beside each config"
    )
    ren.add_argument("--size", default=None, help="WxH or N (a square) in pixels (default: the config's [output] size)")
    ren.add_argument("--view", default=None, help="view preset (default: the config's [camera] view)", choices=VIEWS)
    ren.add_argument(
        "--turntable",
        type=int,
        default=None,
        metavar="N",
        help="render N frames orbiting the scan (NAME_0001.png ...) and an animated GIF preview "
        "(default: the config's [output] turntable)",
    )
    ren.add_argument(
        "--exr",
        action="store_true",
        help="also write a multilayer EXR (beauty, focus, context, one layer per level, depth) beside each PNG",
    )
    ren.add_argument(
        "--svg",
        action="store_true",
        help="also write the line art beside each PNG: a layered SVG of each level's regions and "
        "contour-line strokes (NAME.svg)",
    )
    _name_structures(ren)


def _render_how(ren: argparse.ArgumentParser) -> None:
    """The engine, quality and device, failures."""
    engine_options(ren)
    ren.add_argument("--keep-going", action="store_true", help="continue past failures, report them at the end")


def _demo_args(sub: Any, common: argparse.ArgumentParser) -> None:
    """``demo``: the demo illustration of a bundled sample."""
    demo = sub.add_parser("demo", parents=[common], help="render the demo illustration from a bundled sample scan")
    demo.add_argument("--sample", choices=sorted(SAMPLES), default="CT_HEAD")
    demo.add_argument(
        "--look",
        default="toon_bone",
        help="a shipped look (its name in sample_configs/) or a look file (default: %(default)s)",
    )
    demo.add_argument("--views", default="ANTERIOR,LEFT", help="views side by side (default: %(default)s)")
    demo.add_argument("--output", default="demo/ct_head.png", help="PNG to write (default: %(default)s)")
    demo.add_argument("--size", default="384", help="WxH or N (a square) in pixels per view (default: %(default)s)")
    demo.add_argument("--quality", choices=QUALITIES, default="DRAFT")
    demo.add_argument("--cache-dir", default=None, help="where the .vdb cache goes (default: per-user cache)")


def _gallery_args(sub: Any, common: argparse.ArgumentParser) -> None:
    """``gallery``: contact sheets of the styles, filters, labels and modalities."""
    gal = sub.add_parser("gallery", parents=[common], help="render every style into one contact sheet PNG")
    gal.add_argument("--output", default="demo/gallery.png")
    gal.add_argument("--size", default="320", help="pixels per panel: N or NxN (the panels are square)")
    gal.add_argument("--engine", choices=("CYCLES", "EEVEE"), default="CYCLES")
    gal.add_argument("--quality", choices=QUALITIES, default="FINAL")
    gal.add_argument("--sample", choices=sorted(SAMPLES), default="CT_HEAD")
    gal.add_argument("--cache-dir", default=None)
    gal.add_argument(
        "--filters",
        action="store_true",
        help="the 3D-filter (fig. 25) and image-space effects sheet instead of the styles",
    )
    gal.add_argument(
        "--labels",
        action="store_true",
        help="label levels, hidden labels, ghosting and a cutaway on the abdomen CT and its segmentation "
        "from --shared-data",
    )
    gal.add_argument(
        "--styles2",
        action="store_true",
        help="lit spheres, enhancement, depth cueing and width-controlled contours on the CT head and "
        "the skull-stripped MRI from --shared-data",
    )
    gal.add_argument(
        "--modalities",
        action="store_true",
        help="the looks per kind of scan (CT head, CT abdomen, industrial CT, MRI brain), each on a "
        "real scan of its kind from --shared-data",
    )
    gal.add_argument("--shared-data", default=SHARED_DATA, help="folder of the project's shared scans")


def _batch_args(sub: Any, common: argparse.ArgumentParser) -> None:
    """``batch``: a plan on warm workers or a Dask cluster."""
    bat = sub.add_parser(
        "batch",
        parents=[common],
        help="render a plan of scans x looks x views on warm workers "
        "(this machine's processes, or a Dask cluster with --scheduler)",
    )
    bat.add_argument("plan", help="plan file (.toml, or .csv with scan,look,view columns)")
    bat.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: the plan's, else one per CPU core)"
    )
    bat.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster: the scheduler's address, e.g. tcp://host:8786",
    )
    bat.add_argument("--output", default=None, help="folder for the images (default: the plan's output)")
    bat.add_argument("--retries", type=int, default=None, help="times a failed job is tried again (default 1)")
    bat.add_argument("--no-progress", action="store_true", help="no progress bar")
    bat.add_argument("--cache-dir", default=None)


def _import_args(sub: Any, common: argparse.ArgumentParser) -> None:
    """``import``: scans into the cache."""
    imp = sub.add_parser("import", parents=[common], help="import scans into the cache; print a summary per scan")
    imp.add_argument("scans", nargs="+", help="scan files or DICOM folders")
    imp.add_argument("--orientation", default="", help="override the file's axes, e.g. LPI")
    imp.add_argument("--series-id", default="", help="DICOM series to read (default: the largest)")
    imp.add_argument("--scale", type=float, default=0.001, help="Blender units per mm (default 0.001)")
    imp.add_argument(
        "--labels",
        action="append",
        default=[],
        metavar="PATH",
        help="the segmentation of the scan at the same position (a label map file or a folder of masks)",
    )
    imp.add_argument("--cache-dir", default=None)
    imp.add_argument("--blend", default=None, help="also save a .blend with the imported objects")


def _slicer_args(sub: Any, common: argparse.ArgumentParser) -> None:
    """``slicer-presets``: 3D Slicer presets into look files."""
    sp = sub.add_parser(
        "slicer-presets",
        parents=[common],
        help="convert a 3D Slicer volume-rendering presets.xml into look files (one per preset)",
    )
    sp.add_argument("presets", help="the presets file (Slicer: VolumeRendering/presets.xml, or your own)")
    sp.add_argument("--output", default="slicer_looks", help="folder for the look files (default: %(default)s)")


def _export_mesh_args(sub: Any, common: argparse.ArgumentParser) -> None:
    """``export-mesh``: the surfaces a look shows, as meshes."""
    em = sub.add_parser(
        "export-mesh",
        parents=[common],
        help="write each visible level's and label's surface as a mesh (glTF binary, STL, OBJ)",
    )
    em.add_argument("configs", nargs=1, metavar="LOOK", help="the look or config file (.toml)")
    scan_options(em)
    em.add_argument(
        "--output",
        required=True,
        metavar="DIR",
        help="folder for the meshes (made if missing): LEVEL.glb, LEVEL.stl, LEVEL.obj per visible level "
        "(per label for label levels); a subfolder per scan when --scan is given more than once",
    )
    em.add_argument(
        "--format",
        default=None,
        metavar="LIST",
        help="comma-separated formats out of glb, stl, obj (default: all three)",
    )
    em.add_argument(
        "--faces", type=int, default=None, metavar="N", help="most triangles per mesh, after smoothing (default 50000)"
    )


def parser() -> argparse.ArgumentParser:
    """The parser of ``python -m npr_anatomy_addon`` (and of ``blender_cli.py``)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="print the traceback of a failure, not only its message")
    common.add_argument(
        "--memory-limit",
        type=float,
        default=0.0,
        metavar="GB",
        help="most memory an import may need (default 0: three quarters of this machine's)",
    )
    ap = argparse.ArgumentParser(
        prog="python -m npr_anatomy_addon",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="command", required=True)
    _render_args(
        sub.add_parser("render", parents=[common], help="render config files; --scan applies each look to other scans")
    )
    for add in (_demo_args, _gallery_args, _batch_args, _import_args, _slicer_args, _export_mesh_args):
        add(sub, common)
    plate.plate_args(sub, common, scan_args)
    return ap
