# SPDX-License-Identifier: GPL-3.0-or-later
"""The brain of a whole-head T1 MRI, found from the scan itself (SimpleITK morphology, no model).

In a T1 head MRI the scalp's fat and skin are as bright as the brain, so no transfer function separates
them; what separates them is anatomy: a dark layer (the skull's cortical bone and the cerebrospinal
fluid under it) between the scalp and the brain. The mask follows the classic morphological brain
extraction (thresholds, erosion, the largest component, dilation, hole filling), with the thresholds
taken from the scan's own histogram (``tissue_classes.otsu_bounds``, the import's classes):

1. the head: everything but the air that reaches the scan's box (at 2 mm, for speed), and each voxel's
   depth below the head's surface (``surface_depth``; the box faces are no surface);
2. brain tissue: brighter than the dark class (cerebrospinal fluid, bone, air: the 2nd of 4 Otsu
   classes' upper bound) and no brighter than the deep tissue's brightest (fat is brighter than white
   matter), at least ``MIN_DEPTH`` mm deep (not the skin);
3. eroded by ``ERODE_MM`` (cuts the thin bridges to the scalp, the eyes' muscles and the neck), the
   component holding most of the deepest voxels (the brain is the head's deepest tissue), dilated back
   within the brain tissue;
4. closed over ``CLOSE_MM`` and its holes filled (at 2 mm): the sulci, the fissure between the
   hemispheres and the ventricles' fluid are inside the brain's outline.

A scan where this finds no brain (a CT, a skull-stripped brain, a scan of something else, a mask too
small, too large or filling the whole box) gets a one-line reason instead (``BrainMask.problem``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..io.headers import itk
from ..io.tissue_classes import otsu_bounds
from .surface_depth import depth_below_surface

LABEL = "brain"  # the label's name (what looks select)
COARSE_MM = 2.0  # the grid the head, its depth and the closing are computed on
MIN_DEPTH = 5.0  # mm: shallower voxels are skin and scalp
ERODE_MM = 2.0  # mm: the erosion that cuts the brain from the scalp
CLOSE_MM = 6.0  # mm: the closing that takes the sulci in
DEEP_FRACTION = 0.6  # of the deepest depth: the voxels the brain's component must hold most of
VOLUME_ML = (500.0, 2500.0)  # a plausible brain (adults about 1100-1700 mL with the fluid around it)
RIM_MM = 3.0  # mm: the rim around the brain whose brightness is compared with the brain's
MAX_RIM = 0.9  # the rim's median brightness / the brain's, at most (T1: dark fluid and bone)
MAX_OF_HEAD = 0.8  # a mask above this share of the head: there is no scalp (a skull-stripped brain)


@dataclass
class BrainMask:
    """The brain's voxels ([z, y, x] bool on the scan's grid), or ``None`` and the reason in ``problem``."""

    mask: np.ndarray | None
    problem: str = ""
    volume_ml: float = 0.0
    seconds: float = 0.0

    @property
    def found(self) -> bool:
        return self.mask is not None

    def warning(self, scan: str) -> str:
        """The one line the import reports when there is no brain mask."""
        return f"{scan}: no brain mask: {self.problem}; the look draws the brain without it (by depth below the scalp)"

    def to_dict(self) -> dict:
        """What the import's metadata records."""
        return {
            "found": self.mask is not None,
            "problem": self.problem,
            "volume_ml": round(self.volume_ml, 1),
            "seconds": round(self.seconds, 3),
        }


def find_brain(image: Any, calibrated_hu: bool = False) -> BrainMask:
    """The brain of the whole-head MRI ``image`` (a SimpleITK image as read), or why there is none."""
    t0 = time.perf_counter()
    if calibrated_hu:
        return BrainMask(None, "a CT (Hounsfield units): the brain mask is found in T1-weighted head MRI")
    if image.GetDimension() != 3 or min(image.GetSize()) < 16:
        return BrainMask(None, f"a scan of {image.GetSize()} voxels is too small to hold a head")
    try:
        mask, problem = _brain(image)
    except RuntimeError as exc:  # SimpleITK's filters on degenerate input
        mask, problem = None, f"the brain mask failed ({str(exc).splitlines()[0][:120]})"
    voxel_ml = float(np.prod(image.GetSpacing())) / 1000.0
    volume = float(mask.sum()) * voxel_ml if mask is not None else 0.0
    return BrainMask(None if problem else mask, problem, volume, time.perf_counter() - t0)


def _brain(image: Any) -> tuple:
    sitk = itk()
    image = sitk.Cast(image, sitk.sitkFloat32)
    values = sitk.GetArrayViewFromImage(image)
    spacing = np.array(image.GetSpacing(), float)
    grid = _Coarse(image)
    dark = otsu_bounds(grid.image, 4)  # air | fluid, bone | grey matter | white matter, fat
    depth = _head_depth(grid.image, dark[0])
    head = depth > 0
    if not head.any():
        return None, "no head found (the scan is empty or one value)"
    deep = depth >= DEEP_FRACTION * float(depth.max())
    bright = float(np.percentile(sitk.GetArrayViewFromImage(grid.image)[deep], 99.5)) * 1.05
    tissue = (values > dark[1]) & (values < bright) & grid.up(depth >= MIN_DEPTH)
    core = _largest_deep_part(tissue, grid.up(deep), spacing)
    if core is None:
        return None, "no brain found: the deepest tissue is not brighter than the fluid around it (not a T1 head MRI?)"
    small = _closed(grid.down(core), grid.image) & head
    brain = grid.up(small) | core
    return brain, _implausible(brain, head, spacing, grid.voxel_ml) or _rim(small, grid.image)


class _Coarse:
    """The scan on a grid of about ``COARSE_MM`` (blocks of voxels averaged), and masks between the grids."""

    def __init__(self, image: Any) -> None:
        sitk = itk()
        self.shrink = [max(1, int(round(COARSE_MM / s))) for s in image.GetSpacing()]
        self.image = sitk.BinShrink(image, self.shrink) if max(self.shrink) > 1 else image
        self.shape = image.GetSize()[::-1]
        self.voxel_ml = float(np.prod(self.image.GetSpacing())) / 1000.0

    def up(self, mask: np.ndarray) -> np.ndarray:
        """A coarse mask on the scan's grid: each block its coarse voxel's value (the remainder the last's)."""
        out = mask
        for axis, f in enumerate(self.shrink[::-1]):
            out = np.repeat(out, f, axis=axis)
        pad = [(0, n - m) for n, m in zip(self.shape, out.shape)]
        return np.pad(out, pad, mode="edge") if any(p[1] for p in pad) else out

    def down(self, mask: np.ndarray) -> np.ndarray:
        """A mask on the coarse grid: the blocks at least half in it."""
        sitk = itk()
        img = sitk.GetImageFromArray(mask.astype(np.float32))
        return sitk.GetArrayFromImage(sitk.BinShrink(img, self.shrink)) >= 0.5 if max(self.shrink) > 1 else mask


def _head_depth(coarse: Any, air: float) -> np.ndarray:
    """The depth below the head's surface on the coarse grid, mm (0 outside)."""
    values = itk().GetArrayFromImage(coarse)
    low, span = float(values.min()), max(float(np.ptp(values)), 1e-12)
    return depth_below_surface(((values - low) / span).astype(np.float32), coarse.GetSpacing(), (air - low) / span)


def _ball(mm: float, spacing: np.ndarray) -> list:
    return [max(1, int(round(mm / s))) for s in spacing]


def _largest_deep_part(tissue: np.ndarray, deep: np.ndarray, spacing: np.ndarray) -> np.ndarray | None:
    """The eroded tissue's component that holds most deep voxels, dilated back within the tissue (on the
    tissue's bounding box: the morphology's cost follows the head, not the scan's box)."""
    sitk = itk()
    if not tissue.any():
        return None
    reach = _ball(ERODE_MM + 1.0, spacing)[::-1]
    idx = [np.nonzero(tissue.any(axis=ax))[0] for ax in ((1, 2), (0, 2), (0, 1))]
    box = tuple(slice(max(0, i[0] - r), min(n, i[-1] + r + 1)) for i, r, n in zip(idx, reach, tissue.shape))
    img = sitk.GetImageFromArray(tissue[box].astype(np.uint8))
    img.SetSpacing(tuple(float(s) for s in spacing))
    eroded = sitk.BinaryErode(img, _ball(ERODE_MM, spacing))
    parts = sitk.GetArrayFromImage(sitk.ConnectedComponent(eroded))
    ids, counts = np.unique(parts[deep[box] & (parts > 0)], return_counts=True)
    if not len(ids):
        return None
    core = sitk.GetImageFromArray((parts == ids[np.argmax(counts)]).astype(np.uint8))
    core.CopyInformation(img)
    grown = sitk.GetArrayFromImage(sitk.BinaryDilate(core, _ball(ERODE_MM + 1.0, spacing))).astype(bool)
    out = np.zeros(tissue.shape, bool)
    out[box] = grown & tissue[box]
    return out


def _closed(mask: np.ndarray, coarse: Any) -> np.ndarray:
    """The coarse mask closed over ``CLOSE_MM`` and its holes filled."""
    sitk = itk()
    img = sitk.GetImageFromArray(mask.astype(np.uint8))
    img.CopyInformation(coarse)
    # padded by the closing's reach: a brain cut by the box's face closes up to the face, not short of it
    reach = _ball(CLOSE_MM, np.array(coarse.GetSpacing()))
    closed = sitk.BinaryMorphologicalClosing(sitk.ConstantPad(img, reach, reach, 0), reach)
    closed = sitk.BinaryFillhole(sitk.Crop(closed, reach, reach))
    return sitk.GetArrayFromImage(closed).astype(bool)


def _rim(small: np.ndarray, coarse: Any) -> str:
    """Why the brain (``small``, on the coarse grid) is no brain of a T1 MRI by what surrounds it ("" when it
    may be one): in T1 a dark rim (fluid, then bone) lies around the brain; in a CT the skull is brightest."""
    sitk = itk()
    img = sitk.GetImageFromArray(small.astype(np.uint8))
    img.CopyInformation(coarse)
    grown = sitk.BinaryDilate(img, _ball(RIM_MM, np.array(coarse.GetSpacing())))
    rim = sitk.GetArrayFromImage(grown).astype(bool) & ~small
    values = sitk.GetArrayViewFromImage(coarse)
    ratio = float(np.median(values[rim])) / max(float(np.median(values[small])), 1e-12)
    if ratio > MAX_RIM:
        return (
            f"what surrounds the brain found is {ratio:.1f}x as bright as it (a T1 MRI has a dark rim of fluid "
            "and bone there; a CT, a bright skull): not a T1 head MRI?"
        )
    return ""


def _implausible(brain: np.ndarray, head: np.ndarray, spacing: np.ndarray, coarse_voxel_ml: float) -> str:
    """Why ``brain`` is no brain ("" when it may be one)."""
    ml = float(brain.sum()) * float(np.prod(spacing)) / 1000.0
    head_ml = float(head.sum()) * coarse_voxel_ml
    lo, hi = VOLUME_ML
    if ml < lo:
        return f"the brain found is {ml:.0f} mL, below a brain's {lo:.0f} mL (not a whole-head T1 MRI?)"
    if ml > hi:
        return f"the brain found is {ml:.0f} mL, above a brain's {hi:.0f} mL (not a whole-head T1 MRI?)"
    faces = [brain.take(0, axis=a).any() and brain.take(-1, axis=a).any() for a in range(3)]
    if all(faces):
        return "the brain found touches all six faces of the scan's box (no head around it?)"
    if ml > MAX_OF_HEAD * head_ml:
        return (
            f"the brain found is {100 * ml / head_ml:.0f}% of the head: no scalp and skull around it "
            "(a skull-stripped brain needs no mask)"
        )
    return ""


def with_brain(ids: np.ndarray | None, names: dict, brain: np.ndarray) -> tuple:
    """(ids, names) with the label ``brain`` added: a new id after the label map's (``ids`` [z, y, x], or None
    without one), on the brain's voxels the label map leaves unlabelled (its own labels keep theirs)."""
    label = max(names, default=0) + 1
    out = np.zeros(brain.shape, np.int32) if ids is None else ids.astype(np.int32, copy=True)
    out[brain & (out == 0)] = label
    return out, {**names, label: LABEL}
