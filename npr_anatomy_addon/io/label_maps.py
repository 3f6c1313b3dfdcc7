# SPDX-License-Identifier: GPL-3.0-or-later
"""Segmentation label maps, matched to their scan in patient space. Pure.

A label map is an image of integer label ids (0 = unlabelled) in any of the scan formats, with the
names of its labels from a JSON file beside it (``{"5": "liver", ...}``: ``NAME_labels.json`` or
``NAME.json``, or named explicitly) or, for a 3D Slicer ``.seg.nrrd``, from its header
(``SegmentN_Name`` / ``SegmentN_LabelValue``, with the colours ``SegmentN_Color``). ``read_label_map``
puts it on the scan's grid: as it is when the grids agree, else resampled in patient space with
nearest-neighbour interpolation (SimpleITK), so a label map with another origin, spacing or axis order
lands where its anatomy is; one that does not overlap its scan is refused naming both files. A folder
of binary masks (one structure per file, named by the file, as TotalSegmentator writes them) becomes
one label map: ids 1..N in name order.
``select`` turns a level's label choice (names, ids, glob patterns such as ``rib_*``) into ids.
"""

from __future__ import annotations

import fnmatch
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScanError
from ..volume.normalise import patient_bounds
from . import scan_files
from .headers import itk


@dataclass
class LabelMap:
    image: Any  # SimpleITK image of uint16 ids on the scan's grid
    path: str
    names: dict = field(default_factory=dict)  # id -> name, for every id present
    resampled: bool = False
    names_path: str = ""
    warnings: list = field(default_factory=list)
    colours: dict = field(default_factory=dict)  # id -> (r, g, b) the segmentation gives (a .seg.nrrd's)

    @property
    def ids(self) -> list[int]:
        return sorted(self.names)

    def ids_array(self) -> np.ndarray:
        """The ids as a [z, y, x] int32 array (a copy: the image may go)."""
        return _sitk().GetArrayFromImage(self.image).astype(np.int32)


def _sitk() -> Any:
    return itk()


def _bounds(image: Any) -> np.ndarray:
    return patient_bounds(image)


def _same_grid(a: Any, b: Any) -> bool:
    return (
        a.GetSize() == b.GetSize()
        and np.allclose(a.GetOrigin(), b.GetOrigin(), atol=1e-3)
        and np.allclose(a.GetSpacing(), b.GetSpacing(), rtol=1e-5)
        and np.allclose(a.GetDirection(), b.GetDirection(), atol=1e-5)
    )


def names_file(path: str) -> str:
    """The JSON of label names beside a label map ("" if there is none)."""
    p = Path(path)
    stem = p.name
    for ext in (".seg.nrrd", ".nii.gz", ".nrrd", ".nhdr", ".nii", ".mha", ".mhd"):
        if stem.lower().endswith(ext):
            stem = stem[: -len(ext)]
            break
    for cand in (f"{stem}_labels.json", f"{stem}.json"):
        if (p.parent / cand).is_file():
            return os.fspath(p.parent / cand)
    return ""


def _json_names(path: str) -> dict:
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ScanError(path, f"the label names cannot be read ({exc})") from None
    if not isinstance(data, dict):
        raise ScanError(path, 'the label names must be a JSON object {"id": "name", ...}')
    out = {}
    for k, v in data.items():
        try:
            out[int(k)] = str(v)
        except ValueError:
            raise ScanError(path, f"label id {k!r} is not a whole number") from None
    return out


def _slicer_segments(path: str) -> tuple[dict, dict]:
    """(id -> name, id -> (r, g, b)) of a 3D Slicer .seg.nrrd header (labelmap segmentations)."""
    with open(path, "rb") as fh:
        head = fh.read(1 << 20).split(b"\n\n", 1)[0].decode("utf-8", errors="replace")
    fields = dict(re.findall(r"^(Segment\d+_(?:Name|LabelValue|Color)):=(.*)$", head, re.M))
    names, colours = {}, {}
    for key, name in fields.items():
        if key.endswith("_Name"):
            seg = key[: -len("Name")]
            value = fields.get(seg + "LabelValue", "")
            if value.strip().isdigit():
                names[int(value)] = name.strip()
                try:
                    rgb = tuple(float(c) for c in fields.get(seg + "Color", "").split())
                except ValueError:
                    rgb = ()
                if len(rgb) == 3 and all(0.0 <= c <= 1.0 for c in rgb):
                    colours[int(value)] = rgb
    return names, colours


def read_label_map(path: str, scan_image: Any, scan_path: str = "", names_path: str = "") -> LabelMap:
    """A label map on the scan's grid, with its names; ScanError naming the file (and the scan) when it
    is not a label map or does not overlap the scan."""
    sitk = _sitk()
    p = Path(os.path.abspath(os.fspath(path)))
    scan_files.check_path(p)
    if p.is_dir():
        return _read_masks(p, scan_image, scan_path)
    image, _ = scan_files.read_file(p)
    if image.GetNumberOfComponentsPerPixel() != 1 or image.GetDimension() != 3:
        raise ScanError(p, "is not a 3D label map (one integer label id per voxel)")
    ids = sitk.GetArrayViewFromImage(image)
    if ids.dtype.kind == "f" and not np.array_equal(ids, np.round(ids)):
        raise ScanError(p, "holds fractional values: a label map holds whole label ids")
    if ids.min() < 0 or ids.max() > 65535:
        raise ScanError(p, f"holds label ids from {ids.min():g} to {ids.max():g}; ids are 0 (none) to 65535")
    lo_l, hi_l = _bounds(image)
    lo_s, hi_s = _bounds(scan_image)
    scan_name = os.path.basename(scan_path) or "its scan"
    if np.any(np.minimum(hi_l, hi_s) <= np.maximum(lo_l, lo_s)):
        raise ScanError(
            p,
            f"does not overlap {scan_name}: the label map covers {_box(lo_l, hi_l)}, the scan "
            f"{_box(lo_s, hi_s)} (patient mm): another patient's, or an origin or orientation that "
            "does not match",
        )
    image, resampled = _on_scan_grid(sitk.Cast(image, sitk.sitkUInt16), scan_image)
    present = sorted(int(v) for v in np.unique(sitk.GetArrayViewFromImage(image)) if v)
    if not present:
        raise ScanError(
            p, f"has no labelled voxel inside {scan_name} (the two overlap only where the label map is empty)"
        )
    names_path = names_path or names_file(os.fspath(p))
    known, colours = _slicer_segments(os.fspath(p)) if p.name.lower().endswith(".seg.nrrd") else ({}, {})
    if names_path:
        known = _json_names(names_path)
    names = {i: known.get(i, f"label {i}") for i in present}
    return LabelMap(
        image, os.fspath(p), names, resampled, names_path, colours={i: c for i, c in colours.items() if i in names}
    )


def _on_scan_grid(image: Any, scan_image: Any) -> tuple:
    sitk = _sitk()
    if _same_grid(image, scan_image):
        return image, False
    return sitk.Resample(image, scan_image, sitk.Transform(), sitk.sitkNearestNeighbor, 0, sitk.sitkUInt16), True


MASK_EXTS = (".nii.gz", ".nii", ".nrrd", ".nhdr", ".mha", ".mhd")


def _mask_name(name: str) -> str:
    for ext in (".seg.nrrd",) + MASK_EXTS:
        if name.lower().endswith(ext):
            return name[: -len(ext)]
    return name


def _read_masks(folder: Path, scan_image: Any, scan_path: str) -> LabelMap:
    """A folder of binary masks, one structure per file: ids 1..N in file-name order (voxels two masks
    claim go to the first, with a warning)."""
    sitk = _sitk()
    files = sorted(f for f in folder.iterdir() if f.is_file() and f.name.lower().endswith(MASK_EXTS))
    if not files:
        raise ScanError(
            folder,
            "holds no mask files (.nii.gz, .nii, .nrrd, .mha, .mhd): a folder of masks has one "
            "binary image per structure",
        )
    lo_s, hi_s = _bounds(scan_image)
    size = scan_image.GetSize()
    ids = np.zeros(size[::-1], np.uint16)
    names, warnings, overlap = {}, [], []
    for f in files:
        image, _ = scan_files.read_file(f)
        if image.GetNumberOfComponentsPerPixel() != 1 or image.GetDimension() != 3:
            raise ScanError(f, "is not a 3D mask (one value per voxel)")
        lo_l, hi_l = _bounds(image)
        if np.any(np.minimum(hi_l, hi_s) <= np.maximum(lo_l, lo_s)):
            raise ScanError(
                f,
                f"does not overlap {os.path.basename(scan_path) or 'its scan'}: the mask covers "
                f"{_box(lo_l, hi_l)}, the scan {_box(lo_s, hi_s)} (patient mm)",
            )
        binary = sitk.Cast(sitk.NotEqual(image, 0), sitk.sitkUInt16)
        mask = sitk.GetArrayFromImage(_on_scan_grid(binary, scan_image)[0]).astype(bool)
        if not mask.any():
            warnings.append(f"{f.name}: the mask is empty inside the scan (left out)")
            continue
        label = len(names) + 1
        taken = mask & (ids != 0)
        if taken.any():
            overlap.append(f.name)
        ids[mask & (ids == 0)] = label
        names[label] = _mask_name(f.name)
    if not names:
        raise ScanError(folder, "has no mask with a voxel inside the scan")
    if overlap:
        warnings.append(
            f"{folder.name}: {', '.join(overlap[:5])} overlap earlier masks (the shared voxels "
            "keep the first mask's label)"
        )
    image = sitk.GetImageFromArray(ids)
    image.CopyInformation(scan_image)
    return LabelMap(image, os.fspath(folder), names, True, "", warnings)


def _box(lo: np.ndarray, hi: np.ndarray) -> str:
    return " x ".join(f"{a:.0f}..{b:.0f}" for a, b in zip(lo, hi))


def select(names: dict, spec: str) -> set[int]:
    """The ids a level's label choice names: ``|`` or ``,`` separated names, ids or glob patterns
    (``rib_*``, ``vertebrae_*``); "all" for every label, "unlabelled" for the voxels without one (id 0);
    a part starting with ``-`` takes its labels out again (``all, -liver``). LookError-free: unknown
    names select nothing (``unknown`` says which)."""
    out: set[int] = set()
    drop: set[int] = set()
    for part in (s.strip() for s in re.split(r"[|,]", spec) if s.strip()):
        into = drop if part.startswith("-") else out
        part = part.lstrip("-").strip()
        if part.lower() == "all":
            into |= set(names)
        elif part.lower() in ("unlabelled", "unlabeled"):
            into.add(0)
        elif part.isdigit():
            into |= {int(part)} & set(names)
        else:
            into |= {i for i, n in names.items() if fnmatch.fnmatchcase(n.lower(), part.lower())}
    return out - drop


def unknown(names: dict, spec: str) -> list[str]:
    """The parts of a label choice that select nothing."""
    return [
        part
        for part in (s.strip() for s in re.split(r"[|,]", spec) if s.strip())
        if not select(names, part.lstrip("-"))
    ]
