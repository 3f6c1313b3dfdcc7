# SPDX-License-Identifier: GPL-3.0-or-later
"""BioxelNodes 2.0.3's own import of a scan, as ``bench_import.py``'s ``bioxel`` mode times it.

BioxelNodes (MIT; a Blender add-on that imports scans as OpenVDB volumes) is run here as a baseline only,
from a folder ``bench/setup_bioxelnodes.sh`` makes (``DIR/bioxelnodes``: the add-on's package at its tag
v2.0.3; ``DIR/deps``: the PyPI packages it imports that the project's environment lacks), given as
``--bioxelnodes DIR`` or ``NPR_BENCH_BIOXELNODES=DIR``. Nothing of it is copied into the extension.

What its import does, from the file browser to the layer in the .blend (its ``operators/io.py``), and what
of it runs here, in this order, all of it timed:

1. ``ParseVolumetricData.execute`` (the "Import Volumetric Data" operator, after the "read as" dialog's
   default, Scalar): ``bioxel.parse.parse_volumetric_data`` reads the whole scan (SimpleITK, oriented to
   RAS, transposed to its T, X, Y, Z, C order) and ``np.max`` of it, for the metadata the next dialog shows;
   from the spacing it picks the dialog's default Bioxel Size (:func:`default_size`).
2. ``ImportDataDialog.execute`` (that dialog's OK, every option at its default) writes the job's
   ``config.json`` and starts a second Blender in the background on it; that Blender runs the add-on's
   command ``bioxelnodes_import_worker``, i.e. ``operators.io_worker.main``, called here with the same
   config in this process: it parses the scan again, makes a ``bioxel.layer.Layer``, resamples it to the
   Bioxel Size (``Layer.resize``: ``scipy.ndimage.zoom``, linear), and ``layer.save_layers_to_cache``
   writes the layer's ``data.vdb`` (``cache_layer_data``: an ``openvdb.FloatGrid`` from the whole array,
   ``openvdb.write``), its snapshot (``.npy`` and 32 PNG slices through ``bpy.data.images``) and its
   histogram (matplotlib).
3. ``ImportDataDialog.modal``, once the worker is done: the layers' cache records go into the .blend's
   ``bioxel_layers`` text block (``layer.set_layer_caches``).

Not timed: the second Blender's own start and its loading of the add-on (the bpy module cannot start
one: ``bpy.app.binary_path`` is empty), the dialogs' waits for the user, its first import's render
preset (scene settings, not the import). So the figure is the least a user of it waits.

Its default Bioxel Size resamples the scan to cubes of at least 1 mm (CThead's 2 mm slices to 1 mm: twice
the voxels; a 0.5 mm scan to 1 mm: an eighth); ``--bioxelnodes-size MM`` types another into the dialog.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ENV = "NPR_BENCH_BIOXELNODES"
SIZE_ENV = "NPR_BENCH_BIOXELNODES_SIZE"  # a Bioxel Size (mm) in place of its dialog's default
VERSION = "2.0.3"


def folder(given: str | None) -> str | None:
    """The BioxelNodes folder to run (``--bioxelnodes`` or the environment's ``NPR_BENCH_BIOXELNODES``),
    checked; None when neither names one."""
    path = given or os.environ.get(ENV)
    if not path:
        return None
    path = os.path.abspath(path)
    manifest = os.path.join(path, "bioxelnodes", "blender_manifest.toml")
    try:
        with open(manifest, encoding="utf-8") as fh:
            version = next((ln.split('"')[1] for ln in fh if ln.startswith("version")), "?")
    except OSError:
        raise SystemExit(
            f"{path}: no BioxelNodes package there (no bioxelnodes/blender_manifest.toml); "
            f"make it with bench/setup_bioxelnodes.sh {path}"
        ) from None
    if version != VERSION:
        raise SystemExit(f"{manifest}: BioxelNodes {version}, the benchmark runs {VERSION}")
    return path


def default_size(spacing) -> tuple[tuple[float, float, float], float]:
    """The spacing and Bioxel Size its import dialog opens with (``ParseVolumetricData.execute``): a
    spacing outside about 0.1-10 scaled by a power of ten, then a Bioxel Size of the smallest spacing, at
    least 1. Reproduced because it lives in an operator method that goes on to open the dialog."""
    lo, hi = (math.floor(math.log10(v)) for v in (min(spacing), max(spacing)))
    sx, sy, sz = spacing
    if sz == 1 and lo < -1:
        spacing = (sx * math.pow(10, -lo - 2), sy * math.pow(10, -lo - 2), 1)
    elif lo > 0:
        spacing = tuple(v * math.pow(10, -lo - 1) for v in spacing)
    elif hi < 0:
        spacing = tuple(v * math.pow(10, -hi - 1) for v in spacing)
    return tuple(spacing), max(min(*spacing), 1.0)


def load(path: str):
    """Its modules, loaded before the clock (inside Blender they would be): the add-on's package, its
    dependencies after the environment's own, and Blender's openvdb where the add-on imports it."""
    import bpy  # the add-on's modules import it; its PNG slices are written through it

    sys.path.insert(0, path)
    sys.path.append(os.path.join(path, "deps"))
    bpy.utils.expose_bundled_modules()  # inside Blender ``import openvdb`` works; the bpy wheel ships it aside
    import openvdb  # noqa: F401  (before the add-on's modules, which take it or None when they load)
    from bioxelnodes.bioxel.parse import parse_volumetric_data
    from bioxelnodes.layer import get_layer_caches, set_layer_caches
    from bioxelnodes.operators import io_worker

    return parse_volumetric_data, io_worker, get_layer_caches, set_layer_caches


def import_one(path: str, modules, job: str) -> dict:
    """Its whole import of the scan at ``path`` (steps 1-3 above) into the folder ``job``: the wall time,
    the layer's shape, the .vdb's bytes; raises SystemExit with its error when it fails."""
    parse_volumetric_data, io_worker, get_layer_caches, set_layer_caches = modules
    t = time.perf_counter()
    data, meta = parse_volumetric_data(data_file=path, series_id="")  # 1. the metadata dialog's read
    label_count = int(np.max(data))
    del data
    spacing, bioxel_size = default_size(meta["spacing"])
    bioxel_size = float(os.environ.get(SIZE_ENV) or bioxel_size)  # as a user would type it in the dialog
    # the dialog holds them as Blender float properties (32-bit), and so hands them to the worker
    spacing, bioxel_size = [float(np.float32(v)) for v in spacing], float(np.float32(bioxel_size))
    jobdir = Path(job)
    config = {  # 2. the import dialog's OK: what ImportDataDialog.execute writes for its worker
        "filepath": path,
        "series_id": "",
        "cache_dir": str(jobdir / "layers"),
        "layer_name": meta["description"],
        "orig_shape": list(meta["xyz_shape"]),
        "orig_spacing": spacing,
        "bioxel_size": bioxel_size,
        "read_as": "SCALAR",
        "frame_source": "-1",  # its first choice: the first frame
        "smooth": 0,
        "remap": False,
        "split_channel": False,
        "channel_count": meta["channel_count"],
        "command": "import_layers",
        "addon_name": "bioxelnodes",
        "progress_path": str(jobdir / "progress.json"),
        "result_path": str(jobdir / "result.json"),
        "cancel_path": str(jobdir / "cancel"),
    }
    (jobdir / "config.json").write_text(json.dumps(config), encoding="utf-8")
    io_worker.main([str(jobdir / "config.json")])  # what the worker Blender runs
    result = json.loads((jobdir / "result.json").read_text(encoding="utf-8"))
    if not result.get("ok"):
        raise SystemExit(f"BioxelNodes' import of {path} failed: {result.get('error')}\n{result.get('traceback')}")
    set_layer_caches(get_layer_caches() + result["cache_infos"])  # 3. back in Blender: the layer recorded
    wall = time.perf_counter() - t
    info = result["cache_infos"][0]
    return {
        "wall": wall,
        "label_count": label_count,
        "bioxel_size": bioxel_size,
        "size_given": bool(os.environ.get(SIZE_ENV)),
        "layer_shape": info["shape"],
        "vdb_bytes": sum(f.stat().st_size for f in Path(info["path"]).glob("*.vdb")),
        "voxels": int(math.prod(meta["xyz_shape"])),
        "dense_bytes": int(math.prod(info["shape"])) * 4,  # its one float grid, dense
    }


def run_one(path: str, folder_path: str, cpu, watch_class=None) -> dict:
    """One measured import in this (fresh) process: its modules loaded first, then timed, CPU seconds from
    ``cpu()``, memory and pauses from a ``watch_class()`` where given (the benchmark's watcher)."""
    modules = load(folder_path)
    with tempfile.TemporaryDirectory() as job:
        before = cpu()
        watch = watch_class() if watch_class else None
        out = import_one(path, modules, job)
        if watch is not None:
            out.update(watch.stop())
        out["cpu"] = cpu() - before
    return out


def describe(folder_path: str | None, installed: bool) -> str:
    """The benchmark's closing line about BioxelNodes."""
    if folder_path:
        return f"BioxelNodes {VERSION}: measured (mode bioxel) from {folder_path}"
    return "BioxelNodes: " + ("installed, not measured here" if installed else "not installed here, not measured")
