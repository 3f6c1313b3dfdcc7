# SPDX-License-Identifier: GPL-3.0-or-later
"""A batch plan: which scans, looks and views to render, expanded to jobs. Pure (no Blender).

A plan is a TOML file::

    output = "figures"                    # folder for the images (relative to the plan)
    scans = ["scans/*.nii.gz", "ct/head.mha", "dicom/series_1"]   # files, folders, glob patterns
    looks = ["looks/bone.toml"]           # look files (default: the default look)
    views = ["ANTERIOR", "LEFT"]          # default: each look's own camera view
    labels = "{dir}/{stem}_seg.nii.gz"    # optional: each scan's segmentation, for looks with label levels
                                          # ({dir}: the scan's folder, {stem}: its name without extension)
    size = [256, 256]                     # optional: overrides the looks' [output] size (or 256, "256x192")
    quality = "DRAFT"                     # optional: overrides the looks' render quality
    engine = "CYCLES"                     # optional
    modality = "AUTO"                     # what the scans are (looks made for one kind check it)
    retries = 1                           # a failed job is tried this many times more
    workers = 0                           # local worker processes (0: one per CPU core)

    [[jobs]]                              # and/or single jobs
    scan = "other.mha"
    look = "looks/skin.toml"
    view = "SUPERIOR"
    labels = "other_seg.nii.gz"           # a path or a {dir}/{stem} pattern

or a CSV file with the columns ``scan`` and optionally ``look``, ``view`` and ``labels`` (one job per row; the
rest from the command line). Jobs are named after what they render (``SCAN-LOOK-VIEW.png``) and carry
a content key: a hash of the scan files' bytes (and its label map's) and of the illustration as applied, so a
rerun skips
the images that are already there and made the same way.
"""

from __future__ import annotations

import csv
import dataclasses
import glob
import hashlib
import json
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..core import names
from ..io.import_settings import ImportSettings
from ..io.tissue_classes import MODALITIES
from ..look import config_files as config
from ..look.illustration import VIEWS, Camera, Illustration, Output
from ..look.model import ENGINES, QUALITIES, Look
from ..siblings import kinds, schema
from ..volume.pipeline import PIPELINE_VERSION, source_files

JOB_KEY = "npr_anatomy_job"  # PNG text chunk: the job's content key
TEMP_PREFIX = ".npr-anatomy-job-"  # a job's image while it is written (a killed worker leaves only this)

LookError = schema.LookError
_KEYS = {
    "output",
    "scans",
    "looks",
    "views",
    "labels",
    "size",
    "quality",
    "engine",
    "modality",
    "retries",
    "workers",
    "jobs",
}


@dataclass
class Job:
    name: str  # file name of the image, without .png: SCAN-LOOK-VIEW
    scan: str  # absolute
    look: str  # absolute look file, "" for the default look
    view: str  # "" for the look's own view
    output: str = ""  # absolute PNG path
    key: str = ""  # content key (scan bytes + illustration as applied)
    labels: str = ""  # absolute path of the scan's label map (or folder of masks), "" for none

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Plan:
    path: str
    output: str
    jobs: list = field(default_factory=list)
    size: list | None = None
    quality: str = ""
    engine: str = ""
    modality: str = "AUTO"
    retries: int = 1
    workers: int = 0

    def overrides(self) -> dict:
        """What every job takes from the plan instead of its look."""
        return {"size": self.size, "quality": self.quality, "engine": self.engine, "modality": self.modality}


def _expand_scans(patterns: list, base: str, where: str) -> list:
    out = []
    for pattern in patterns:
        if not isinstance(pattern, str) or not pattern:
            raise LookError(f"{where}: expected file, folder or glob pattern strings, got {pattern!r}")
        full = os.path.join(base, os.path.expanduser(pattern))
        hits = sorted(glob.glob(full, recursive=True)) if glob.has_magic(full) else [full]
        if not hits:
            raise LookError(f"{where}: the pattern {pattern!r} matches no file (looked in {base})")
        out += [os.path.abspath(h) for h in hits]
    return list(dict.fromkeys(out))


def _labels_for(pattern: object, scan: str, base: str, where: str) -> str:
    """A scan's label map from a path or a ``{dir}``/``{stem}`` pattern ("" without one)."""
    if not pattern:
        return ""
    if not isinstance(pattern, str):
        raise LookError(f"{where}: expected a path or a pattern such as '{{dir}}/{{stem}}_seg.nii.gz', got {pattern!r}")
    try:
        path = pattern.format(dir=os.path.dirname(scan), stem=names.stem(scan))
    except (KeyError, IndexError, ValueError):
        raise LookError(f"{where}: {pattern!r}: the pattern knows {{dir}} and {{stem}} only") from None
    return os.path.abspath(os.path.join(base, path))


def _choice(value: object, options: tuple, where: str) -> str:
    if value in ("", None):
        return ""
    if value not in options:
        raise LookError(f"{where}: {value!r} is not one of {', '.join(options)}")
    return str(value)


def _names(jobs: list, output: str) -> list:
    """SCAN-LOOK-VIEW names, unique: scans of one name in different folders get a short path hash."""
    scans = names.unique_stems([j.scan for j in jobs])
    for j in jobs:
        j.name = "-".join([scans[j.scan], names.stem(j.look) if j.look else "default", (j.view or "view").lower()])
        j.output = os.path.join(output, j.name + ".png")
    seen: dict = {}
    for j in jobs:
        if j.name in seen:
            raise LookError(
                f"the plan renders {j.name}.png twice ({seen[j.name]} and {j.scan}): list each scan, look and view once"
            )
        seen[j.name] = j.scan
    return jobs


def load_plan(path: str, output: str | None = None) -> Plan:
    """Read a TOML or CSV plan; LookError naming the plan and the problem."""
    path = os.path.abspath(os.fspath(path))
    base = os.path.dirname(path)
    try:
        if path.lower().endswith(".csv"):
            with open(path, newline="", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
            data = {"jobs": rows}
        else:
            with open(path, "rb") as fh:
                data = tomllib.load(fh)
    except FileNotFoundError:
        raise LookError(f"{path}: plan not found") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, csv.Error) as exc:
        raise LookError(f"{path}: not a readable plan ({exc})") from None
    try:
        return _plan(data, path, base, output)
    except LookError as exc:
        raise LookError(f"{path}: {exc}") from None


def _plan(data: dict, path: str, base: str, output: str | None) -> Plan:
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise LookError(f"unknown key(s) {', '.join(map(repr, unknown))}; known keys: {', '.join(sorted(_KEYS))}")
    out = os.path.abspath(output or os.path.join(base, str(data.get("output", "batch"))))
    plan = Plan(
        path,
        out,
        quality=_choice(data.get("quality"), QUALITIES, "quality"),
        engine=_choice(data.get("engine"), ENGINES, "engine"),
        modality=_choice(data.get("modality"), MODALITIES, "modality") or "AUTO",
    )
    for key, lo, hi in (("retries", 0, 10), ("workers", 0, 256)):
        value = data.get(key, getattr(plan, key))
        if not isinstance(value, int) or not lo <= value <= hi:
            raise LookError(f"{key}: expected a whole number from {lo} to {hi}, got {value!r}")
        setattr(plan, key, value)
    if "size" in data:
        plan.size = kinds.parse_image_size("size", data["size"])
    looks = [os.path.abspath(os.path.join(base, p)) for p in data.get("looks", [])] or [""]
    views = [_choice(v, VIEWS, "views") for v in data.get("views", [])] or [""]
    jobs = [
        Job("", s, lk, v, labels=_labels_for(data.get("labels"), s, base, "labels"))
        for s in _expand_scans(data.get("scans", []), base, "scans")
        for lk in looks
        for v in views
    ]
    for i, row in enumerate(data.get("jobs", [])):
        where = f"jobs[{i}]"
        if not isinstance(row, dict) or not row.get("scan"):
            raise LookError(f"{where}: expected a table (or CSV row) with 'scan' (and 'look', 'view', 'labels')")
        extra = sorted(set(row) - {"scan", "look", "view", "labels"})
        if extra:
            raise LookError(
                f"{where}: unknown key(s) {', '.join(map(repr, extra))}; known keys: scan, look, view, labels"
            )
        look = os.path.abspath(os.path.join(base, row["look"])) if row.get("look") else ""
        jobs += [
            Job(
                "",
                s,
                look,
                _choice(row.get("view"), VIEWS, f"{where}.view"),
                labels=_labels_for(row.get("labels"), s, base, f"{where}.labels"),
            )
            for s in _expand_scans([row["scan"]], base, f"{where}.scan")
        ]
    if not jobs:
        raise LookError("no jobs: list scans (and looks, views) or [[jobs]]")
    plan.jobs = _names(jobs, out)
    return plan


# --------------------------------------------------------------------------------------------
# What a job makes, and its content key
# --------------------------------------------------------------------------------------------


def illustration(job: Job, overrides: dict) -> object:
    """The illustration a job renders: its look file (or the default look) with the plan's view, size,
    quality and engine; one PNG (no turntable, no EXR); the scan read with its own geometry."""
    if job.look:
        ill = config.load(job.look, need_scan=False)
        look, camera, output = ill.look, ill.camera, ill.output
    else:
        look, camera, output = Look(), Camera(), Output()
    if overrides.get("quality") or overrides.get("engine"):
        look = dataclasses.replace(
            look,
            render=dataclasses.replace(
                look.render,
                quality=overrides.get("quality") or look.render.quality,
                engine=overrides.get("engine") or look.render.engine,
            ),
        )
    if job.view:
        camera = dataclasses.replace(camera, view=job.view)
    output = dataclasses.replace(output, size=list(overrides.get("size") or output.size), turntable=0, exr=False)
    return Illustration(
        job.scan,
        ImportSettings(modality=overrides.get("modality") or "AUTO"),
        look,
        camera,
        output.validate(),
        labels=job.labels,
    )


_digests: dict = {}  # (file, size, mtime)... -> digest: each scan is hashed once per process


def scan_digest(path: str) -> str:
    """sha256 of every file a scan is read from (header and data file, or a DICOM folder's files)."""
    files = source_files(Path(os.path.abspath(path)))
    stamp = tuple((os.fspath(f), os.stat(f).st_size, os.stat(f).st_mtime_ns) for f in files)
    if stamp not in _digests:
        h = hashlib.sha256()
        for f in files:
            h.update(os.path.basename(f).encode() + b"\0")
            with open(f, "rb") as fh:
                h.update(hashlib.file_digest(fh, "sha256").digest())
        _digests[stamp] = h.hexdigest()
    return _digests[stamp]


def content_key(job: Job, ill: Illustration) -> str:
    """16 hex digits of the scan's bytes and the illustration as applied (every setting written out)."""
    text = config.dumps(config.to_dict(dataclasses.replace(ill, scan=""), full=True))
    imp = json.dumps(ill.import_settings.to_dict(), sort_keys=True)
    labels = scan_digest(job.labels) if job.labels else ""
    h = hashlib.sha256(f"{PIPELINE_VERSION}\0{scan_digest(job.scan)}\0{labels}\0{imp}\0{text}".encode())
    return h.hexdigest()[:16]
