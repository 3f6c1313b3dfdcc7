# SPDX-License-Identifier: GPL-3.0-or-later
"""Scan file -> cached .vdb + metadata: the import pipeline without Blender.

``prepare_volume`` is what the import operator runs on its worker thread, what scripts call, and
what the tests and the benchmark measure. The cache key covers the source (path, size and
modification time of every file it is read from), the import settings and ``PIPELINE_VERSION``:
change any of them and the grids are recomputed; otherwise the existing .vdb is reused.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from ..core.errors import CacheError
from ..core.files import replaced_atomically
from ..io import tissue_classes
from ..io.import_settings import ImportSettings
from ..io.label_maps import read_label_map
from ..io.readers import read_scan
from ..io.scan_files import check_path
from .brain_mask import LABEL as BRAIN
from .brain_mask import find_brain, with_brain
from .grid_writer import GridWriter, send_final, write_in_child
from .normalise import (
    Progress,
    compute_grids,
    extreme_values_note,
    index_to_patient,
    patient_bounds,
    patient_to_object,
)
from .steps import in_background
from .vdb_grids import built_grid, write_vdb

PIPELINE_VERSION = 9  # 8: the brain mask (a label "brain") when asked for; no normals at the box faces;
# 9: index_to_object (the material keeps the extinction within the voxel centres)


def user_cache_dir() -> str:
    """Per-user cache folder used when no .blend is saved and no preference is set."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    if os.name == "nt":
        base = os.environ.get("LOCALAPPDATA", base)
    elif os.uname().sysname == "Darwin":
        base = os.path.join(os.path.expanduser("~"), "Library", "Caches")
    return os.path.join(base, "npr_anatomy")


def ensure_cache_dir(folder: str) -> str:
    folder = os.path.abspath(os.path.expanduser(os.fspath(folder)))
    try:
        os.makedirs(folder, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe-", dir=folder)
        os.close(fd)
        os.remove(probe)
    except OSError as exc:
        raise CacheError(
            f"cache folder {folder} is not writable ({exc.strerror or exc}); "
            "choose another one in the add-on preferences (or pass --cache-dir)"
        ) from None
    return folder


def source_files(path: Path) -> list[Path]:
    """The files a scan is read from: the file (and a detached header's data file), or a folder's files."""
    if path.is_dir():
        return sorted(p for p in path.iterdir() if p.is_file())
    files = [path]
    lower = path.name.lower()
    if lower.endswith((".mhd", ".nhdr")):
        try:
            text = path.read_text("latin-1", errors="replace")[:65536]
        except OSError:
            text = ""
        m = re.search(r"^\s*(?:ElementDataFile\s*=|data file\s*:)\s*(.+?)\s*$", text, re.M | re.I)
        if m and (path.parent / m.group(1)).is_file():
            files.append(path.parent / m.group(1))
    return files


def cache_key(path: str | os.PathLike[str], settings: ImportSettings, labels: tuple = ()) -> str:
    """The cache entry's key: the scan's files, the label map's files (``labels``: its paths, the
    names file too) and the settings."""
    path = Path(os.fspath(path)).expanduser().resolve()
    extra = [Path(os.fspath(p)).expanduser().resolve() for p in labels if p]
    h = hashlib.sha256()
    h.update(
        json.dumps(
            {
                "v": PIPELINE_VERSION,
                "source": str(path),
                "labels": [str(p) for p in extra],
                "settings": settings.to_dict(),
            },
            sort_keys=True,
        ).encode()
    )
    for f in [f for p in [path, *extra] for f in source_files(p)]:
        try:
            st = f.stat()
            h.update(f"{f.name}:{st.st_size}:{st.st_mtime_ns};".encode())
        except OSError:
            pass
    return h.hexdigest()[:20]


def cache_paths(path: str, settings: ImportSettings, cache_dir: str, labels: tuple = ()) -> tuple[str, str]:
    stem = Path(os.fspath(path).rstrip("/\\")).name
    for ext in (".gz", ".nii", ".mhd", ".mha", ".nrrd", ".nhdr"):
        if stem.lower().endswith(ext):
            stem = stem[: -len(ext)]
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", stem) or "scan"
    key = cache_key(path, settings, labels)
    base = os.path.join(os.fspath(cache_dir), f"{stem}-{key}")
    return base + ".vdb", base + ".json"


@dataclass
class PreparedVolume:
    vdb_path: str
    meta: dict
    from_cache: bool = False
    warnings: list = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.meta.get("name", "Scan")


def _labels_meta(label_map, brain) -> dict:
    """The import metadata's ``labels``: the label map's (path, names, colours) and the brain mask's label."""
    if label_map is None and brain is None:
        return {}
    names = dict(label_map.names) if label_map else {}
    if brain is not None and brain.found:
        names[max(names, default=0) + 1] = BRAIN
    return {
        "path": label_map.path if label_map else "",
        "names_path": label_map.names_path if label_map else "",
        "names": {str(k): v for k, v in names.items()},
        "colours": {str(k): list(v) for k, v in label_map.colours.items()} if label_map else {},
        "resampled": label_map.resampled if label_map else False,
    }


def _meta(scan, settings: ImportSettings, grids, label_map=None, brain=None) -> dict:
    image = scan.image
    bounds = patient_bounds(image)
    p2o = patient_to_object(image, settings)
    obj_bounds = (p2o[:3, :3] @ bounds.T).T + p2o[:3, 3]
    spacing = [float(s) for s in image.GetSpacing()]
    tissue = grids.tissue_box
    name = Path(scan.path.rstrip("/\\")).name
    for ext in (".gz", ".nii", ".mhd", ".mha", ".nrrd", ".nhdr"):
        if name.lower().endswith(ext):
            name = name[: -len(ext)]
    return {
        "version": PIPELINE_VERSION,
        "name": name or "Scan",
        "source": os.path.abspath(scan.path),
        "series_id": scan.series_id,
        "modality": tissue_classes.modality(settings.modality, scan.modality, scan.calibrated_hu),
        "classes": {},  # filled in by _with_classes
        "size": [int(s) for s in image.GetSize()],
        "spacing": spacing,
        "origin": [float(s) for s in image.GetOrigin()],
        "direction": [float(s) for s in image.GetDirection()],
        "scale": settings.scale,
        "voxel_size": min(spacing) * settings.scale,
        "bounds": [list(map(float, obj_bounds.min(axis=0))), list(map(float, obj_bounds.max(axis=0)))],
        # ITK voxel index (x, y, z, 1) -> object space, column vectors (the material's clean cut at the box)
        "index_to_object": (p2o @ index_to_patient(image)).tolist(),
        "tissue_bounds": [list(map(float, tissue.min(axis=0))), list(map(float, tissue.max(axis=0)))],
        "value_min": scan.value_min,
        "value_max": scan.value_max,
        "calibrated_hu": scan.calibrated_hu,
        "mapping": grids.mapping.to_dict(),
        "gradient_scale": grids.gradient_scale,
        "active_fraction": grids.active_fraction,
        "histogram": grids.histogram,
        "filtered_grids": [
            n
            for n, a in (("density_filtered", grids.density_filtered), ("normal_filtered", grids.normal_filtered))
            if a is not None
        ],
        "settings": settings.to_dict(),
        "warnings": list(scan.warnings)
        + [w for w in [extreme_values_note(scan, grids.mapping)] if w]
        + (label_map.warnings if label_map else [])
        + ([brain.warning(os.path.basename(scan.path.rstrip("/\\")))] if brain and not brain.found else []),
        "labels": _labels_meta(label_map, brain),
        "brain_mask": brain.to_dict() if brain else {},
    }


def prepare_volume(
    path: str,
    settings: ImportSettings | None = None,
    cache_dir: str | None = None,
    progress: Progress | None = None,
    use_cache: bool = True,
    memory_limit: float = 0,
    labels: str = "",
    label_names: str = "",
    responsive: bool = False,
) -> PreparedVolume:
    """Read, normalise and grid a scan; reuse the cached .vdb when source and settings are unchanged.

    ``labels``: its segmentation, a label map file or a folder of masks (``label_maps``), matched to the
    scan in patient space and stored as the grid ``label_ids``; ``label_names``: its names file
    (default: the JSON beside it).

    ``memory_limit``: bytes the import may need (0: three quarters of this machine's memory); a scan
    that needs more is refused before anything is allocated.

    ``responsive``: a UI runs in this process (the import on a thread of its own): the grids are then
    built and written by a child process, so that no grid's building or writing holds this process's GIL
    (``grid_writer``).

    Raises ScanError (bad input), CacheError (cache folder unusable) or Cancelled.
    """
    settings = (settings or ImportSettings()).validate()
    progress = progress or Progress()
    path = os.path.abspath(os.path.expanduser(os.fspath(path)))
    check_path(Path(path))  # before anything opens it: a pipe would block, a link loop is not "missing"
    labels, label_names = (
        os.path.abspath(os.path.expanduser(os.fspath(p))) if p else "" for p in (labels, label_names)
    )
    for p in (labels, label_names):
        if p:
            check_path(Path(p))
    cache_dir = os.path.abspath(os.path.expanduser(os.fspath(cache_dir or user_cache_dir())))
    made_dir = not os.path.isdir(cache_dir)
    cache_dir = ensure_cache_dir(cache_dir)
    try:
        return _prepare(path, settings, cache_dir, progress, use_cache, memory_limit, (labels, label_names), responsive)
    except BaseException:
        if made_dir:  # a failed first import leaves no empty cache folder behind
            try:
                os.rmdir(cache_dir)
            except OSError:
                pass
        raise


def _prepare(
    path: str,
    settings: ImportSettings,
    cache_dir: str,
    progress: Progress,
    use_cache: bool,
    memory_limit: float,
    labels: tuple = ("", ""),
    responsive: bool = False,
) -> PreparedVolume:
    vdb_path, meta_path = cache_paths(path, settings, cache_dir, labels)
    if use_cache and os.path.isfile(vdb_path) and os.path.isfile(meta_path):
        try:
            with open(meta_path, encoding="utf-8") as fh:
                meta = json.load(fh)
            if meta.get("version") == PIPELINE_VERSION:
                progress.stage(0.0, 1.0, "Loaded from cache")
                progress.update(1.0)
                return PreparedVolume(vdb_path, meta, from_cache=True, warnings=meta.get("warnings", []))
        except (OSError, ValueError):
            pass  # unreadable cache entry: recompute and overwrite it

    # for a UI, the writer process starts now: its Python loads while the grids are computed
    writer = GridWriter.start() if responsive else None
    try:
        built: dict = {}  # here, not for a UI: the grids built as soon as their values are final
        zeros = None if writer is None else writer.zeros  # for a UI: computed where the writer reads them
        grids, meta = _grids(path, settings, progress, memory_limit, labels, _density_done(built, writer), zeros)
        progress.stage(0.75, 1.0, "Writing OpenVDB grids")
        if writer is None:
            write_vdb(vdb_path, grids, meta, progress, built)  # the classes computed meanwhile
        else:
            write_in_child(writer, vdb_path, grids, meta, progress)
        del grids
    finally:
        built.clear()  # drop the nanobind objects now (avoids leak warnings at exit)
        if writer is not None:
            writer.stop()  # still waiting for its grids when the import failed before the write
    meta = meta()
    with replaced_atomically(meta_path, ".json") as tmp, open(tmp, "w", encoding="utf-8") as fh:
        json.dump(meta, fh, indent=1)
    return PreparedVolume(vdb_path, meta, from_cache=False, warnings=meta["warnings"])


def _grids(
    path: str,
    settings: ImportSettings,
    progress: Progress,
    memory_limit: float,
    labels: tuple,
    density_done: Callable,
    zeros: Callable | None = None,
) -> tuple:
    """The scan's grids and the cache entry's metadata: ``(VolumeGrids, the function that gives it)``
    (:func:`_with_classes`). ``density_done``, ``zeros``: ``compute_grids``'s (:func:`_density_done`)."""
    progress.stage(0.0, 0.15, "Reading scan")
    scan = read_scan(
        path,
        series_id=settings.series_id,
        orientation=settings.orientation,
        memory_limit=memory_limit,
        filtered=settings.filter != "NONE",
    )
    progress.check()
    otsu = _otsu_beside(scan, settings)
    label_map = None
    if labels[0]:
        progress.stage(0.15, 0.2, "Reading the label map")
        label_map = read_label_map(labels[0], scan.image, scan.path, labels[1])
        progress.check()
    brain = None
    if settings.brain_mask and not (label_map and BRAIN in label_map.names.values()):  # the user's own wins
        progress.stage(0.2 if labels[0] else 0.15, 0.3, "Finding the brain")
        brain = find_brain(scan.image, scan.calibrated_hu)
        progress.check()
    grids_progress = _SubProgress(progress, 0.3 if brain else 0.2 if labels[0] else 0.15, 0.75)
    grids = compute_grids(scan, settings, grids_progress, density_done, zeros)
    ids = label_map.ids_array() if label_map is not None else None
    if brain is not None and brain.mask is not None:
        ids, _ = with_brain(ids, label_map.names if label_map else {}, brain.mask)
    grids.label_ids = ids
    meta = _meta(scan, settings, grids, label_map, brain)
    return grids, _with_classes(settings, scan.calibrated_hu, grids.mapping, meta, otsu)


def _density_done(built: dict, writer: GridWriter | None) -> Callable:
    """``compute_grids``'s ``density_done``: the density's grid built into ``built``, or for a UI handed to its
    ``writer``, whose child builds it (the filter meanwhile runs on other threads: building a grid holds the
    GIL, SimpleITK does not)."""

    def done(density, box, index_to_object):
        if writer is None:
            built["density"] = built_grid("density", density, box, index_to_object)
        else:
            send_final(writer, "density", density, box, index_to_object)

    return done


def _otsu_beside(scan, settings: ImportSettings) -> Future | None:
    """The Otsu thresholds of a scan without Hounsfield units, computed from now on on a thread of their own
    (SimpleITK lets go of the GIL: on a core the import's single-threaded steps leave idle); only their sample
    is kept, not the scan."""
    if scan.calibrated_hu:
        return None
    return in_background(
        tissue_classes.sample_otsu_bounds, tissue_classes.otsu_sample(scan.image), settings.class_count
    )


def _with_classes(settings: ImportSettings, calibrated: bool, mapping, meta: dict, otsu) -> Callable[[], dict]:
    """The function that gives ``meta`` with the scan's tissue classes (``otsu``: :func:`_otsu_beside`'s), waited
    for only when the .vdb's metadata is written, once its grids are built."""

    def completed() -> dict:
        meta["classes"] = tissue_classes.classes(
            None, calibrated, settings.class_count, mapping, otsu.result() if otsu else None
        )
        return meta

    return completed


class _SubProgress(Progress):
    """Maps a child's 0..1 stages into [start, end] of a parent's progress."""

    def __init__(self, parent: Progress, start: float, end: float):
        super().__init__()
        self._parent, self._a, self._b = parent, start, end

    @property
    def cancelled(self):
        return self._parent.cancelled

    @cancelled.setter
    def cancelled(self, value):
        if value:
            self._parent.cancel()

    def update(self, local, message=None):
        super().update(local, message)
        self._parent._span = (self._a, self._b)
        self._parent.update(self.fraction, message)
