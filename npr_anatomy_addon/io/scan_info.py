# SPDX-License-Identifier: GPL-3.0-or-later
"""What the import knows about a scan (the pipeline's metadata), typed, decoded once.

The metadata travels with the volume datablock as JSON (so a saved .blend keeps it); everything
that reads it goes through :func:`ScanInfo.decode`, which parses each distinct JSON text once, so
property getters, panel polls and draws do not decode JSON again and again.
"""

from __future__ import annotations

import json
from functools import lru_cache


class ScanInfo:
    """The import metadata of a scan: ``meta`` is the plain dict; the rest are typed views of it."""

    __slots__ = ("meta",)

    def __init__(self, meta: dict) -> None:
        self.meta = meta

    @staticmethod
    def decode(text: str) -> "ScanInfo | None":
        return _decode(text)

    def __bool__(self) -> bool:
        return bool(self.meta)

    @property
    def source(self) -> str:
        return self.meta.get("source", "")

    @property
    def size(self) -> list:
        return self.meta.get("size", [])

    @property
    def spacing(self) -> list:
        return self.meta.get("spacing", [])

    @property
    def voxel_size(self) -> float:
        return float(self.meta["voxel_size"])

    @property
    def mapping(self) -> dict:
        return self.meta.get("mapping") or {"low": 0.0, "high": 1.0}

    @property
    def unit(self) -> str:
        return self.mapping.get("unit") or ""

    def to_units(self, density: float) -> float:
        """A density (0..1) in the scan's original units (HU for CT)."""
        m = self.mapping
        return float(m["low"]) + density * (float(m["high"]) - float(m["low"]))

    def to_density(self, value: float) -> float:
        m = self.mapping
        lo, hi = float(m["low"]), float(m["high"])
        return min(1.0, max(0.0, (value - lo) / (hi - lo)))

    @property
    def value_range(self) -> tuple[float, float]:
        return float(self.meta.get("value_min", 0)), float(self.meta.get("value_max", 0))

    @property
    def histogram(self) -> list:
        return self.meta.get("histogram") or []

    @property
    def filtered_grids(self) -> list:
        return self.meta.get("filtered_grids", [])

    @property
    def settings(self) -> dict:
        return self.meta.get("settings", {})

    @property
    def label_names(self) -> dict:
        """id -> name of the label map it was imported with ({} without one)."""
        return {int(k): v for k, v in (self.meta.get("labels") or {}).get("names", {}).items()}

    @property
    def label_colours(self) -> dict:
        """id -> (r, g, b) the segmentation gives (a 3D Slicer .seg.nrrd's), {} without."""
        return {int(k): tuple(v) for k, v in (self.meta.get("labels") or {}).get("colours", {}).items()}

    @property
    def label_sources(self) -> dict:
        """The label map it was imported with, as ``prepare_volume`` keywords (re-imports); {} without."""
        lab = self.meta.get("labels") or {}
        return {"labels": lab["path"], "label_names": lab.get("names_path", "")} if lab.get("path") else {}

    def box(self, key: str = "bounds") -> list:
        """[lo, hi] in object space: "bounds" (the whole grid) or "tissue_bounds" (above air)."""
        return self.meta.get(key) or self.meta["bounds"]


@lru_cache(maxsize=64)
def _decode(text: str) -> ScanInfo | None:
    try:
        meta = json.loads(text)
    except (TypeError, ValueError):
        return None
    return ScanInfo(meta) if isinstance(meta, dict) else None
