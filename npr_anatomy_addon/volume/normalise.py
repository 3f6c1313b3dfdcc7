# SPDX-License-Identifier: GPL-3.0-or-later
"""Scan -> normalised volume (numpy): density, normals, gradient magnitude, placement.

Second step of the flow. Pure numpy/SimpleITK, no Blender, no files.

Conventions
- Arrays are in SimpleITK/numpy order ``[z, y, x]``.
- Object space of the Blender volume object = LPS patient space in millimetres times ``scale``
  (Blender +X = patient left, +Y = posterior, +Z = superior, so a head faces Blender's front view, -Y),
  shifted so the scan's centre sits at the origin unless ``keep_origin``.
- ``normal`` is the vector -grad(density) in object space (it points out of dense tissue), scaled so that
  its length, the ``gradient``, is |grad(density)| divided by its 99.5th percentile inside the active
  region, clipped to [0, 1]: the shader's unit normal is its direction, and one grid read gives both
  (pipeline 7; before, a unit-normal grid and a gradient-magnitude grid).
- Sparsity: voxels whose density is below ``air_threshold`` and that do not touch such a voxel
  (1-voxel dilation) are set to exactly 0 in every grid; the .vdb writer makes them inactive.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..core.errors import Cancelled
from ..io.headers import itk
from ..io.import_settings import ImportSettings
from ..io.readers import Scan
from . import filters3d
from .gradients import normals
from .open_faces import open_faces
from .steps import BLOCK_VOXELS, in_blocks
from .vdb_grids import finished_normals


class Progress:
    """Progress and cancellation shared between a worker and whoever shows it.

    ``update(fraction, message)`` may be called from any thread; ``cancel()`` asks the worker to stop,
    which it does at its next ``check()`` (or, inside a SimpleITK filter, at the filter's next
    progress event).
    """

    def __init__(self, callback: Callable | None = None) -> None:
        self.fraction = 0.0
        self.message = ""
        self.cancelled = False
        self._callback = callback
        self._span = (0.0, 1.0)
        self._on_cancel: list = []

    def stage(self, start: float, end: float, message: str) -> None:
        self._span = (start, end)
        self.update(0.0, message)

    def update(self, local: float, message: str | None = None) -> None:
        a, b = self._span
        self.fraction = a + (b - a) * max(0.0, min(1.0, local))
        if message is not None:
            self.message = message
        if self._callback is not None:
            self._callback(self.fraction, self.message)

    def cancel(self) -> None:
        self.cancelled = True
        for hook in list(self._on_cancel):
            hook()

    def when_cancelled(self, hook: Callable) -> Callable:
        """Call ``hook`` (from the cancelling thread) when cancelled, at once if already; returns the
        function that takes it back. For work that waits without checking, like a child process."""
        self._on_cancel.append(hook)
        if self.cancelled:
            hook()
        return lambda: self._on_cancel.remove(hook) if hook in self._on_cancel else None

    def check(self) -> None:
        if self.cancelled:
            raise Cancelled()

    def watch_filter(self, filt: Any) -> Any:
        """Report a SimpleITK filter's progress and abort it when cancelled."""
        sitk = itk()

        def on_progress():
            if self.cancelled:
                filt.Abort()
            else:
                self.update(filt.GetProgress())

        filt.AddCommand(sitk.sitkProgressEvent, on_progress)


@dataclass
class IntensityMapping:
    """Original units -> density in [0, 1]: density = (value - low) / (high - low), clipped."""

    mode: str  # "HU" or "PERCENTILE"
    low: float
    high: float
    unit: str = ""  # "HU" for calibrated CT, "" for scanner units

    def to_density(self, value: Any) -> np.ndarray:
        return np.clip((np.asarray(value, dtype=np.float64) - self.low) / (self.high - self.low), 0.0, 1.0)

    def to_original(self, density: float) -> Any:
        return self.low + np.asarray(density, dtype=np.float64) * (self.high - self.low)

    def to_dict(self) -> dict:
        return {"mode": self.mode, "low": self.low, "high": self.high, "unit": self.unit}


def intensity_mapping(scan: Scan, settings: ImportSettings) -> IntensityMapping:
    mode = settings.intensity
    if mode == "AUTO":
        mode = "HU" if scan.calibrated_hu else "PERCENTILE"
    if mode == "HU":
        return IntensityMapping("HU", float(settings.hu_low), float(settings.hu_high), "HU")
    lo, hi = (float(v) for v in scan.percentiles([settings.percentile_low, settings.percentile_high]))
    if hi <= lo:  # very peaked histograms: fall back to the full range
        lo, hi = scan.value_min, scan.value_max
    return IntensityMapping("PERCENTILE", lo, hi, "HU" if scan.calibrated_hu else "")


HISTOGRAM_SAMPLE = 4_000_000  # at most this many active densities in the metadata's histogram
FLOAT32_MAX = float(np.finfo(np.float32).max)
FLT_NEAR = 1e-3  # within a thousandth of the float32 limit: "near"


def extreme_values_note(scan: Scan, mapping: IntensityMapping) -> str:
    """One line when the scan's values come near the float32 limit (3.4e38) or beyond it: the densities are
    mapped in float64 first, so they are right, but such values are rarely intensities; says the window used."""
    big = max(abs(scan.value_min), abs(scan.value_max))
    if big < FLT_NEAR * FLOAT32_MAX:
        return ""
    where = "beyond" if big > FLOAT32_MAX else "near"
    return (
        f"{os.path.basename(scan.path.rstrip('/'))}: its values reach {big:.3g}, {where} the float32 limit "
        f"({FLOAT32_MAX:.3g}); read in float64, densities 0..1 from the {mapping.mode.lower()} window "
        f"{mapping.low:.4g} .. {mapping.high:.4g} (check the scan's value type and scaling)"
    )


@dataclass
class VolumeGrids:
    density: np.ndarray  # [z, y, x] float32 in [0, 1]
    normal: np.ndarray  # [z, y, x, 3] object space, length = gradient (0..1): float32 for a scan of one
    #                                gradient slab (the .vdb save rounds it to half floats), else half floats to be
    #                                finished with ``normal_factor`` (``finished_normal``)
    index_to_object: np.ndarray  # 4x4, column vectors: object = M @ (x, y, z, 1), x/y/z = ITK index
    mapping: IntensityMapping
    active_fraction: float
    histogram: list = field(default_factory=list)  # 64 bins of density over the active region, max = 1
    tissue_index_box: tuple | None = None  # ITK index (x, y, z) min/max of voxels above air (None: all)
    tissue_box: np.ndarray | None = None  # object-space (lo, hi) of the voxels above air (2 x 3)
    gradient_scale: float = 1.0  # |grad| (density per mm) that maps to gradient 1.0
    density_filtered: np.ndarray | None = None  # the 3D-filtered density (ImportSettings.filter)
    normal_filtered: np.ndarray | None = None  # normals of the filtered density
    label_ids: np.ndarray | None = None  # [z, y, x] int32 label ids of a label map on the scan's grid
    normal_factor: float | None = None  # None: ``normal`` holds the normals; else -grad times a power of two

    def finished_normal(self) -> np.ndarray:
        """[z, y, x, 3] float32: the normal grid's values (before the .vdb's half floats), in one array."""
        n = self.normal.astype(np.float32)
        return n if self.normal_factor is None else finished_normals(n, self.normal_factor)

    @property
    def gradient(self) -> np.ndarray:
        """[z, y, x] float32 in [0, 1]: the normalised gradient magnitude, the normal vector's length."""
        n = self.finished_normal()
        return np.minimum(np.sqrt(np.einsum("...i,...i->...", n, n)), np.float32(1.0))


def index_to_patient(image: Any) -> np.ndarray:
    """4x4 (column vectors): LPS millimetres = M @ (x, y, z, 1) for ITK voxel index (x, y, z)."""
    d = np.array(image.GetDirection(), dtype=np.float64).reshape(3, 3)
    s = np.array(image.GetSpacing(), dtype=np.float64)
    m = np.eye(4)
    m[:3, :3] = d * s[None, :]
    m[:3, 3] = image.GetOrigin()
    return m


def patient_to_object(image: Any, settings: ImportSettings) -> np.ndarray:
    """4x4: object space = scale * (LPS - centre), centre = 0 when keep_origin."""
    m = np.eye(4) * settings.scale
    m[3, 3] = 1.0
    if not settings.keep_origin:
        centre = patient_bounds(image).mean(axis=0)
        m[:3, 3] = -settings.scale * centre
    return m


def patient_bounds(image: Any) -> np.ndarray:
    """(2, 3) min/max corners, in LPS mm, of the box covered by the voxels (half a voxel beyond centres)."""
    m = index_to_patient(image)
    size = np.array(image.GetSize(), dtype=np.float64)
    corners = np.array(
        [[x, y, z, 1.0] for x in (-0.5, size[0] - 0.5) for y in (-0.5, size[1] - 0.5) for z in (-0.5, size[2] - 0.5)]
    )
    pts = (m @ corners.T).T[:, :3]
    return np.stack([pts.min(axis=0), pts.max(axis=0)])


def compute_grids(
    scan: Scan,
    settings: ImportSettings,
    progress: Progress | None = None,
    density_done: Callable | None = None,
    zeros: Callable | None = None,
) -> VolumeGrids:
    """The scan's grids. ``density_done(density, tissue_index_box, index_to_object)``: called as soon as the
    density grid's values are final (a scan of one gradient slab: while its gradients are filtered on other
    threads; the import builds the density's OpenVDB grid then), not at all for a bigger scan.
    ``zeros(shape, dtype)``: where the density and a big scan's normals are computed into (a UI's import:
    shared memory its writer process reads them from; None: arrays of this process)."""
    sitk = itk()
    progress = progress or Progress()
    image = scan.image
    mapping = intensity_mapping(scan, settings)
    m = patient_to_object(image, settings) @ index_to_patient(image)

    progress.stage(0.0, 0.1, "Normalising intensities")
    values = sitk.GetArrayViewFromImage(image)
    density = normalised(values, mapping, None if zeros is None else zeros(values.shape, np.float32))
    progress.check()

    progress.stage(0.1, 0.2, "Finding air")
    active = _dilate(density >= np.float32(settings.air_threshold))
    active_fraction = float(np.count_nonzero(active)) / active.size
    box = _index_box(active)
    progress.check()

    progress.stage(0.2, 0.75, "Computing gradients")
    found = {}

    def beside(done=density_done):  # what needs only the density and the air: while one slab is filtered
        _zero_beyond(density, active)  # (the filter has its own copy of the density)
        found.update(hist=density_histogram(density, active, active_fraction), tissue=tissue_box(active, m))
        if done is not None:
            done(density, box, m)

    # unit normal x normalised magnitude, clipped to 1: one vec3 grid for both (half floats, as saved)
    normal, gscale, factor = normals(density, image, settings, active, box, progress, beside=beside, zeros=zeros)
    open_faces(normal)  # where the field of view ends, tissue is cut: no surface there
    if not found:  # several slabs: after the last
        beside(None)
    dens_f, norm_f = _filtered(density, image, settings, active, box, progress)
    progress.update(1.0)
    return VolumeGrids(
        density=density,
        normal=normal,
        index_to_object=m,
        mapping=mapping,
        active_fraction=active_fraction,
        histogram=found["hist"],
        gradient_scale=gscale,
        normal_factor=factor,
        tissue_index_box=box,
        tissue_box=found["tissue"],
        density_filtered=dens_f,
        normal_filtered=norm_f,
    )


def density_histogram(density: np.ndarray, active: np.ndarray, active_fraction: float) -> list:
    """64 bins of the density over the active voxels (every k-th in C order, at most HISTOGRAM_SAMPLE), the
    largest 1: ``np.histogram(..., 64, (0, 1))``'s counts, a block of slices at a time (no copy of the active
    voxels' densities). For densities in [0, 1] numpy's bin of a value is floor(64 x), 63 for 1: its edges
    k / 64 and the products 64 x are exact in binary floating point."""
    every = max(1, int(active_fraction * density.size) // HISTOGRAM_SAMPLE)
    counts, seen = np.zeros(64, np.int64), 0
    step = max(1, BLOCK_VOXELS // max(1, density[0].size))
    for z in range(0, len(density), step):
        values = density[z : z + step][active[z : z + step]]
        bins = (values[(-seen) % every :: every] * np.float32(64.0)).astype(np.intp)
        counts += np.bincount(np.minimum(bins, 63, out=bins), minlength=64)
        seen += values.size
    return (counts / counts.max()).round(4).tolist() if counts.max() > 0 else [0.0] * 64


def _filtered(density, image, settings: ImportSettings, active, box, progress: Progress) -> tuple:
    """``(density_filtered, normal_filtered)`` of the 3D filter the settings ask for (None: none)."""
    dens_f = norm_f = None
    if settings.filter != "NONE":
        progress.stage(0.95, 0.99, f"3D {settings.filter.lower()} filter")
        dens_f = filters3d.apply(density, settings.filter, settings.filter_radius)
        np.clip(dens_f, 0.0, 1.0, out=dens_f)
        progress.check()
        if settings.filter_normals:
            norm_f = open_faces(normals(dens_f, image, settings, active, box, progress, clip=False)[0])  # unit
        dens_f[~active] = 0.0
    return dens_f, norm_f


def normalised(values: np.ndarray, mapping: IntensityMapping, out: np.ndarray | None = None) -> np.ndarray:
    """float32 density in [0, 1] of values in any type (into ``out``, float32 of their shape, when given).
    Wide types and extreme values are mapped in float64, a slab at a time, before the cast: values beyond
    float32's range (1e38, float64 1e300) keep their order instead of turning into inf (halves keep
    ``high - low`` finite for the widest float64 ranges); ordinary int16/float32 scans take the float32 path."""
    out = np.empty(values.shape, np.float32) if out is None else out
    small = max(abs(mapping.low), abs(mapping.high)) < 1e30
    if small and (values.dtype.kind in "iu" and values.dtype.itemsize <= 4 or values.dtype == np.float32):
        # the usual case (int16 CT, float32 MRI of ordinary range): float32 is exact enough, 10x faster
        low, inv = np.float32(mapping.low), np.float32(1.0 / (mapping.high - mapping.low))

        def block(z0, z1):
            part = out[z0:z1]
            part[...] = values[z0:z1]
            part -= low
            part *= inv
            np.clip(part, 0.0, 1.0, out=part)

        in_blocks(block, values.shape[0], values[0].size)
        return out
    low, half_span = mapping.low * 0.5, mapping.high * 0.5 - mapping.low * 0.5
    step = max(1, (4 << 20) // max(1, values[0].size))
    for z in range(0, values.shape[0], step):
        slab = values[z : z + step].astype(np.float64)
        slab *= 0.5
        slab -= low
        slab /= half_span
        np.clip(slab, 0.0, 1.0, out=slab)
        out[z : z + step] = slab
    return out


def _zero_beyond(density: np.ndarray, active: np.ndarray) -> None:
    """``density`` 0 outside ``active`` (times the mask: the same numbers), a block of slices per core."""
    in_blocks(lambda a, b: np.multiply(density[a:b], active[a:b], out=density[a:b]), len(density), density[0].size)


def _dilate(mask: np.ndarray) -> np.ndarray:
    """3x3x3 box dilation of a boolean array (separable: one pass per axis)."""
    for axis in range(3):
        src = mask
        mask = src.copy()
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(1, None), slice(None, -1)
        mask[tuple(lo)] |= src[tuple(hi)]
        mask[tuple(hi)] |= src[tuple(lo)]
    return mask


def tissue_box(mask: np.ndarray, index_to_object: np.ndarray) -> np.ndarray:
    """Object-space (lo, hi) box of the True voxels of a [z, y, x] mask, tight for any direction
    matrix (the box of the index box is not, for an oblique grid). A linear function takes its
    extremes over a row of voxels at the row's ends, so the first and last voxel of every row along
    x are enough (at most 2 x ny x nz points, not every voxel)."""
    rows = mask.any(axis=2)
    if not rows.any():
        rows = np.ones(mask.shape[:2], bool)
        first, last = np.zeros(mask.shape[:2], int), np.full(mask.shape[:2], mask.shape[2] - 1)
    else:
        first = np.argmax(mask, axis=2)
        last = np.empty_like(first)
        step = max(1, BLOCK_VOXELS // max(1, mask[0].size))
        for z in range(0, len(mask), step):  # a block at a time: argmax copies a reversed view whole
            last[z : z + step] = mask.shape[2] - 1 - np.argmax(mask[z : z + step, :, ::-1], axis=2)
    z, y = np.nonzero(rows)
    pts = np.stack([np.concatenate([first[z, y], last[z, y]]), np.concatenate([y, y]), np.concatenate([z, z])])
    m = index_to_object[:3, :3]
    obj = m @ pts.astype(np.float64) + index_to_object[:3, 3:4]
    half = 0.5 * np.abs(m).sum(axis=1)  # half the object-space box of one voxel
    return np.stack([obj.min(axis=1) - half, obj.max(axis=1) + half])


def _index_box(mask: np.ndarray) -> tuple:
    """ITK-order (x, y, z) min/max index of the True voxels of a [z, y, x] mask (whole grid if none)."""
    spans = []
    for axis in (2, 1, 0):  # x, y, z
        other = tuple(a for a in range(3) if a != axis)
        hit = np.flatnonzero(mask.any(axis=other))
        spans.append((int(hit[0]), int(hit[-1])) if hit.size else (0, mask.shape[axis] - 1))
    return tuple(s[0] for s in spans), tuple(s[1] for s in spans)
