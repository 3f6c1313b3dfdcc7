# SPDX-License-Identifier: GPL-3.0-or-later
"""Output names made from input paths: a scan's or look's stem, and stems kept apart where two scans
in different folders share a file name (two patients' ``CT.nii.gz``), so no output overwrites another."""

from __future__ import annotations

import hashlib
import os
import re

__all__ = ["stem", "unique_stems"]

# Longest first: ``.nii.gz`` before ``.nii``; a DICOM folder keeps its name.
_EXTENSIONS = (".nii.gz", ".toml", ".mhd", ".mha", ".nrrd", ".nhdr", ".nii", ".dcm")


def stem(path: str) -> str:
    """The file's name without its scan or look extension, with only ``A-Za-z0-9_.-`` kept."""
    name = os.path.basename(os.path.normpath(path))
    for ext in _EXTENSIONS:
        if name.lower().endswith(ext):
            name = name[: -len(ext)]
            break
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "scan"


def unique_stems(paths: list) -> dict:
    """Each distinct path's stem; where different paths share one, each gets ``_`` and a 6-digit hash of
    its absolute path (the same path always the same name, whatever the other paths are)."""
    full = {p: os.path.abspath(os.path.normpath(p)) for p in paths}
    by_stem: dict = {}
    for p, absolute in full.items():
        by_stem.setdefault(stem(p), set()).add(absolute)
    out = {}
    for p, absolute in full.items():
        name = stem(p)
        out[p] = name if len(by_stem[name]) == 1 else f"{name}_{hashlib.sha1(absolute.encode()).hexdigest()[:6]}"
    return out
