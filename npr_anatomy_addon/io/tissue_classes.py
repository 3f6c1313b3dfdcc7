# SPDX-License-Identifier: GPL-3.0-or-later
"""Tissue classes of a scan and its modality.

CT in Hounsfield units has physical classes (air, fat, soft tissue, contrast, bone, metal) at fixed
HU. Data without a physical scale (MRI, scanner-number or industrial CT) get their classes from
their own histogram: SimpleITK's multi-threshold Otsu on a sample of the voxels, so "the brightest
class" or "class 2 of 4" means the same on every scan of a kind. The classes are stored with the
object (import metadata) in original units and in the volume's density.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .headers import itk

MODALITIES = ("AUTO", "CT", "CTA", "MRI_T1", "MRI_T2", "OTHER")
MODALITY_DOCS = {
    "AUTO": "From the DICOM Modality tag (CT, MR), or CT when the values are Hounsfield units; else Other",
    "CT": "CT (Hounsfield units or scanner numbers)",
    "CTA": "CT angiography (contrast-filled vessels)",
    "MRI_T1": "MRI, T1-weighted (fat and white matter bright)",
    "MRI_T2": "MRI, T2-weighted or FLAIR (fluid bright)",
    "OTHER": "Anything else: industrial or micro-CT, microscopy...",
}
# Physical CT classes: name and lower bound in HU (the first class starts at -infinity).
HU_CLASSES = (
    ("air", None),
    ("fat", -200.0),
    ("soft tissue", -30.0),
    ("contrast", 150.0),
    ("bone", 300.0),
    ("metal", 2500.0),
)
_SAMPLE = 2_000_000  # voxels the histogram classes are computed from (a deterministic stride)


def modality(settings_modality: str, dicom_modality: str, calibrated_hu: bool, description: str = "") -> str:
    """The scan's modality: the import setting, or (AUTO) what the file says."""
    if settings_modality != "AUTO":
        return settings_modality
    tag = dicom_modality.upper()
    if tag == "MR":
        return "MRI_T2" if any(k in description.upper() for k in ("T2", "FLAIR", "STIR")) else "MRI_T1"
    if tag == "CT" or calibrated_hu:
        return "CT"
    return "OTHER"


def classes(image: Any, calibrated_hu: bool, count: int, mapping: Any, otsu: list | None = None) -> dict:
    """The intensity classes: ``{"method": "hu" | "otsu", "names": [...], "bounds": [...],
    "density": [...]}``; ``bounds`` are the lower bounds of classes 2..N in the scan's units,
    ``density`` the same in the volume's density (0..1, clipped). ``otsu``: ``otsu_bounds(image, count)``
    when already computed (the import runs it beside its other work)."""
    if calibrated_hu:
        names = [n for n, _ in HU_CLASSES]
        bounds = [b for _, b in HU_CLASSES[1:]]
        method = "hu"
    else:
        bounds = otsu_bounds(image, count) if otsu is None else list(otsu)
        names = [f"class {i + 1}" for i in range(len(bounds) + 1)]
        method = "otsu"
    span = float(mapping.high) - float(mapping.low)
    density = [float(np.clip((b - float(mapping.low)) / span, 0.0, 1.0)) for b in bounds]
    return {"method": method, "names": names, "bounds": [float(b) for b in bounds], "density": density}


def otsu_bounds(image: Any, count: int) -> list[float]:
    """``count - 1`` ascending thresholds that split the scan's values into ``count`` classes
    (SimpleITK's OtsuMultipleThresholds on a sample of the voxels)."""
    return sample_otsu_bounds(otsu_sample(image), count)


def otsu_sample(image: Any) -> Any:
    """The voxels the classes are computed from: every k-th along each axis, at most about ``_SAMPLE``."""
    stride = max(1, round((np.prod(image.GetSize()) / _SAMPLE) ** (1.0 / 3.0)))
    return image[::stride, ::stride, ::stride] if stride > 1 else image


def sample_otsu_bounds(sample: Any, count: int) -> list[float]:
    """:func:`otsu_bounds` of an :func:`otsu_sample`."""
    sitk = itk()
    f = sitk.OtsuMultipleThresholdsImageFilter()
    f.SetNumberOfThresholds(count - 1)
    f.SetNumberOfHistogramBins(256)
    f.Execute(sitk.Cast(sample, sitk.sitkFloat32))
    return sorted(float(t) for t in f.GetThresholds())


def classes_text(info_classes: dict, unit: str) -> str:
    """One line for the panel, e.g. "Otsu: 4 classes, bounds 35 | 118 | 260"."""
    if not info_classes:
        return ""
    bounds = " | ".join(f"{b:.4g}" for b in info_classes["bounds"])
    if info_classes["method"] == "hu":
        return f"HU classes: {', '.join(info_classes['names'])}"
    return f"Otsu: {len(info_classes['names'])} classes, bounds {bounds} {unit}".rstrip()


class PlacementError(ValueError):
    """A look places a peak or level on a class or value this scan does not have."""


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def place(spec: str, meta: dict, centre: bool, clip: bool = True) -> float:
    """The density that ``spec`` names on the scan of ``meta`` (import metadata).

    ``spec``: a density ("0.45"), a value in the scan's units ("300 HU", "250 units"), a class by
    number ("class 3", "class 3 of 4"), "brightest" / "darkest", or a named class ("bone",
    "soft tissue": CT in HU only), or alternatives separated by "|", the first the scan has
    ("bone | class 4 of 4": CT in HU, else the brightest of four classes). ``centre``: the class's
    middle (a peak) instead of its lower bound (a level threshold). ``clip=False``: a value in the scan's units
    outside its intensity window gives a density below 0 or above 1 (where a transfer function's point lies,
    to be cut at the window). PlacementError says what the scan lacks."""
    if "|" in spec:  # alternatives: the first that this scan has ("bone | class 4 of 4")
        errors = []
        for alternative in spec.split("|"):
            try:
                return place(alternative, meta, centre, clip)
            except PlacementError as exc:
                errors.append(str(exc))
        raise PlacementError("; ".join(errors))
    text = " ".join(spec.lower().split())
    value = _number(text)
    if value is not None:
        return float(np.clip(value, 0.0, 1.0))
    info = meta.get("classes") or {}
    mapping = meta.get("mapping") or {"low": 0.0, "high": 1.0, "unit": ""}
    unit = mapping.get("unit") or "units"
    words = text.split(" ")
    if len(words) == 2 and _number(words[0]) is not None:
        if words[1] == "hu" and unit != "HU":
            raise PlacementError(f"'{spec}' is in Hounsfield units, but this scan is not (its values are {unit})")
        low, high = float(mapping["low"]), float(mapping["high"])
        density = (float(words[0]) - low) / (high - low)
        return float(np.clip(density, 0.0, 1.0)) if clip else float(density)
    names = info.get("names", [])
    index = _class_index(text, spec, names, info.get("method", ""))
    bounds = [0.0] + list(info.get("density", [])) + [1.0]
    return (bounds[index] + bounds[index + 1]) / 2 if centre else bounds[index]


def _class_index(text: str, spec: str, names: list, method: str) -> int:
    n = len(names)
    if not n:
        raise PlacementError(f"'{spec}' names a tissue class, but this scan has none (import it again)")
    if text in ("brightest", "densest"):
        return n - 1
    if text == "darkest":
        return 0
    words = text.split(" ")
    if words[0] == "class" and len(words) in (2, 4) and words[1].isdigit():
        k = int(words[1])
        if len(words) == 4 and (words[2] != "of" or not words[3].isdigit()):
            raise PlacementError(f"'{spec}': expected 'class K' or 'class K of N'")
        if len(words) == 4 and int(words[3]) != n:
            raise PlacementError(
                f"'{spec}' asks for {words[3]} classes, but this scan has {n} "
                f"({'Hounsfield classes' if method == 'hu' else 'set Intensity classes on import'})"
            )
        if not 1 <= k <= n:
            raise PlacementError(f"'{spec}': this scan has classes 1 to {n}")
        return k - 1
    if text in names:
        return names.index(text)
    if text in {name for name, _ in HU_CLASSES}:
        raise PlacementError(f"'{spec}' is a CT class (Hounsfield units); this scan's classes are class 1 to {n}")
    raise PlacementError(
        f"'{spec}': not a density, a value with its unit, 'class K of N', 'brightest', or one of {', '.join(names)}"
    )
