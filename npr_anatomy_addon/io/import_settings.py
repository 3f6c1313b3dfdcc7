# SPDX-License-Identifier: GPL-3.0-or-later
"""How a scan becomes a normalised volume: the import's settings (one schema for the import
dialog, the re-import dialog, configs and scripts)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..siblings import schema
from .readers import orientation_direction
from .tissue_classes import MODALITIES, MODALITY_DOCS

LookError = schema.LookError
INTENSITY_MODES = ("AUTO", "HU", "PERCENTILE")
FILTERS_3D = ("NONE", "BOX", "BILATERAL", "KUWAHARA")
ORIENTATIONS = ("LPS", "LPI", "RPS", "RPI", "LAS", "LAI", "RAS", "RAI")


class _Orientation(schema.Text):
    """ "" (from the file) or axis letters; in the dialog a drop-down whose "FILE" stands for ""."""

    def props(self, name, default, update, ctx):
        props = schema.blender().props

        items = [("FILE", "From file", "Use the direction stored in the file")] + [
            (c, c, f"Index axes x, y, z point to the patient's {c[0]}, {c[1]}, {c[2]} (L/R, P/A, S/I)")
            for c in ORIENTATIONS
        ]
        return {name: props.EnumProperty(items=items, default="FILE", **self.prop_args(name, update))}

    def read(self, pg, name):
        value = getattr(pg, name)
        return "" if value == "FILE" else value

    def write(self, pg, name, value, ctx):
        schema.set_if_changed(pg, name, value or "FILE")


@dataclass
class ImportSettings(schema.Settings):
    """How a scan becomes a normalised volume.

    Density rule (``intensity``):
    - ``HU``: CT in Hounsfield units; density = (HU - hu_low) / (hu_high - hu_low), clipped to [0, 1].
      The default window -1024..1700 HU puts air at 0, water/soft tissue near 0.38-0.40 and dense bone
      at 1.0.
    - ``PERCENTILE``: uncalibrated data (scanner numbers, MRI); the percentiles ``percentile_low`` and
      ``percentile_high`` of all voxel values map to 0 and 1.
    - ``AUTO``: HU when the file says CT (DICOM) or its air sits near -1000, otherwise PERCENTILE.
    """

    scale: float = schema.num(0.001, 1e-6, 1e3, "Blender units per millimetre (0.001: real size)")
    intensity: str = schema.choice(
        "AUTO",
        INTENSITY_MODES,
        "How scan values become densities 0..1",
        label="Intensities",
        docs={
            "AUTO": "Hounsfield window for CT in HU, robust percentiles otherwise",
            "HU": "CT in Hounsfield units: map the HU window to density 0..1",
            "PERCENTILE": "Uncalibrated data: map two percentiles of the values to 0..1",
        },
    )
    hu_low: float = schema.num(-1024.0, -5000, 5000, "Hounsfield value that becomes density 0", label="HU low")
    hu_high: float = schema.num(1700.0, -5000, 5000, "Hounsfield value that becomes density 1", label="HU high")
    percentile_low: float = schema.num(
        0.5, 0, 100, "Percentile of the values that becomes density 0", label="Low percentile"
    )
    percentile_high: float = schema.num(
        99.9, 0, 100, "Percentile of the values that becomes density 1", label="High percentile"
    )
    air_threshold: float = schema.num(0.1, 0.0, 0.9, "Density below this is empty air (inactive voxels, not stored)")
    smoothing: float = schema.num(1.0, 0.3, 5.0, "Gaussian sigma of the gradient, in voxels", label="Normal smoothing")
    orientation: str = field(
        default="",
        metadata={
            "kind": _Orientation(
                doc="Override the file's axis directions (for files whose metadata is wrong), e.g. LPI; "
                "empty: from the file"
            )
        },
    )
    keep_origin: bool = schema.flag(
        False, "Place the scan at its patient coordinates instead of the world origin", label="Keep scanner origin"
    )
    series_id: str = schema.text("", "DICOM series to import; empty: the largest in the folder", label="Series ID")
    modality: str = schema.choice(
        "AUTO",
        MODALITIES,
        "What kind of scan this is (the looks per modality and the tissue classes use it)",
        docs=MODALITY_DOCS,
    )
    class_count: int = schema.integer(
        4,
        2,
        8,
        "Intensity classes found in scans without a physical scale "
        "(MRI, scanner numbers): Otsu thresholds on the scan's own histogram",
        label="Intensity classes",
    )
    brain_mask: bool = schema.flag(
        False,
        "Find the brain of a whole-head T1 MRI and keep it as the label 'brain' "
        "(looks bring it into focus, ghost or cut away the scalp and skull); a look "
        "that needs it asks for it",
        label="Brain mask",
    )
    # 3D abstraction filter on the density, computed once: an extra grid ``density_filtered`` (and
    # ``normal_filtered`` from it when filter_normals) that each level can use (LevelStyle.filtered).
    # radius: box / Kuwahara half-size in voxels; bilateral: the spatial sigma in voxels.
    filter: str = schema.choice(
        "NONE",
        FILTERS_3D,
        "Abstraction filter on the density, computed once at import into an extra grid "
        "that levels can use (Levels > Abstraction > 3D-filtered)",
        label="3D filter",
        docs={
            "NONE": "No filtered grid",
            "BOX": "Mean over a cube",
            "BILATERAL": "Edge-preserving blur (slow on large scans)",
            "KUWAHARA": "Mean of the most uniform of 8 octant cubes: flattens, keeps edges",
        },
    )
    filter_radius: float = schema.num(2.0, 1.0, 6.0, "Voxels (bilateral: spatial sigma)")
    filter_normals: bool = schema.flag(
        True, "Also recompute normals from the filtered density", label="Normals from filtered"
    )

    def rules(self) -> None:
        if self.hu_high <= self.hu_low:
            raise LookError(f"hu_high: {self.hu_high!r} must be above hu_low ({self.hu_low!r})")
        if self.percentile_high <= self.percentile_low:
            raise LookError(f"percentile_high: {self.percentile_high!r} must be above percentile_low")
        if self.orientation:
            try:
                orientation_direction(self.orientation)
            except ValueError as exc:
                raise LookError(f"orientation: {exc}") from None
