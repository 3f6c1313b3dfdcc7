# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading scans with SimpleITK, with clear messages for bad input.

This is the first step of the one-way flow: file -> :class:`Scan` (a 3D SimpleITK image in LPS patient
coordinates plus what we learnt about it). Nothing here touches Blender.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScanError
from . import dicom
from . import headers as scan_formats
from .scan_files import check_path, file_format, read_dicom, read_file
from .value_stats import ValueStats

# Axis letters of an orientation code: the patient direction an index axis points towards, in
# LPS patient coordinates (DICOM/ITK): +x = Left, +y = Posterior, +z = Superior.
_AXIS_LETTERS: dict[str, tuple[float, ...]] = {
    "L": (1.0, 0.0, 0.0),
    "R": (-1.0, 0.0, 0.0),
    "P": (0.0, 1.0, 0.0),
    "A": (0.0, -1.0, 0.0),
    "S": (0.0, 0.0, 1.0),
    "I": (0.0, 0.0, -1.0),
}


def _sitk():
    return scan_formats.itk()


@dataclass
class Scan:
    """A 3D scan in patient (LPS) coordinates, ready to be normalised."""

    image: Any  # SimpleITK.Image, scalar, 3D
    path: str
    series_id: str = ""
    calibrated_hu: bool = False  # values are Hounsfield units (CT)
    modality: str = ""
    value_min: float = 0.0
    value_max: float = 0.0
    warnings: list[str] = field(default_factory=list)
    stats: ValueStats | None = field(default=None, repr=False, compare=False)  # made at the first percentile

    def percentiles(self, q: list) -> np.ndarray:
        """``np.percentile`` of a sample of the values (``value_stats``), float64, one per ``q``."""
        if self.stats is None:
            self.stats = ValueStats(_sitk().GetArrayViewFromImage(self.image))
        return self.stats.percentiles(q)

    @property
    def size(self) -> tuple[int, int, int]:
        x, y, z = self.image.GetSize()
        return int(x), int(y), int(z)

    @property
    def spacing(self) -> tuple[float, float, float]:
        x, y, z = self.image.GetSpacing()
        return float(x), float(y), float(z)


def _scan_error(path, problem):
    return ScanError(path, problem)


def orientation_direction(code: str) -> np.ndarray:
    """Direction matrix (columns = index axes in LPS) for a 3-letter code such as ``"LPI"``."""
    code = code.strip().upper()
    if len(code) != 3 or any(c not in _AXIS_LETTERS for c in code):
        raise ValueError(f"orientation code {code!r} must be three letters from L/R, P/A, S/I, e.g. 'LPS'")
    cols = np.array([_AXIS_LETTERS[c] for c in code]).T
    if abs(abs(np.linalg.det(cols)) - 1.0) > 1e-6:
        raise ValueError(f"orientation code {code!r} names one patient axis twice")
    return cols


def direction_code(direction: np.ndarray) -> str:
    """The orientation code of a direction matrix (columns = index axes in LPS), e.g. "LPS"; an
    oblique matrix gets the nearest letters and the word "oblique"."""
    letters = {v: k for k, v in _AXIS_LETTERS.items()}
    code = ""
    for col in np.asarray(direction, dtype=float).T:
        i = int(np.argmax(np.abs(col)))
        unit = tuple(int(np.sign(col[i])) if j == i else 0 for j in range(3))
        code += letters[unit]
    oblique = np.abs(np.asarray(direction)).max(axis=0).min() < 0.999
    return f"{code}, oblique" if oblique else code


list_dicom_series = dicom.list_series


def read_scan(
    path: str | os.PathLike[str],
    series_id: str = "",
    orientation: str = "",
    memory_limit: float = 0,
    filtered: bool = False,
) -> Scan:
    """Read a scan file or DICOM folder into a :class:`Scan`.

    ``orientation``: empty to trust the file, or a 3-letter code (``"LPI"``: index x runs to the patient's
    left, y to posterior, z to inferior) for files whose direction metadata is missing or wrong.
    ``memory_limit``: bytes an import may need (0: three quarters of this machine's memory).
    Raises :class:`~.errors.ScanError` with a message naming the file and the problem.
    """
    path = Path(os.fspath(path)).expanduser()
    check_path(path)

    modality = ""
    warnings: list[str] = []
    if path.is_dir():
        image, series_id, modality = read_dicom(path, series_id, memory_limit, filtered)
    elif file_format(path)[0] == "DICOM":
        image, series_id, modality = read_dicom(path.parent, series_id, memory_limit, filtered)
        path = path.parent
    else:
        image, warnings = read_file(path, memory_limit, filtered)

    image = _as_3d_scalar(image, path)
    _check_geometry(image, path)

    if orientation:
        _override_orientation(image, path, orientation, warnings)

    image, arr = _replace_non_finite(image, path, warnings)
    vmin, vmax = float(arr.min()), float(arr.max())
    if vmin == vmax:
        raise _scan_error(path, f"all voxels have the same value ({vmin:g}): nothing to show")

    scan = Scan(image, os.fspath(path), series_id, False, modality, vmin, vmax, warnings, ValueStats(arr))
    # Hounsfield units: DICOM CT, or data whose air sits near -1000 (no uncalibrated scanner stores
    # negative values there).
    scan.calibrated_hu = modality == "CT" or (float(scan.percentiles([0.5])[0]) <= -500.0 and vmin >= -3100)
    scan.modality = modality or ("CT" if scan.calibrated_hu else "")
    return scan


def _override_orientation(image: Any, path: Path, orientation: str, warnings: list) -> None:
    """``image``'s direction replaced by the orientation code's (a warning when the file said otherwise)."""
    try:
        direction = orientation_direction(orientation)
    except ValueError as exc:
        raise _scan_error(path, str(exc)) from None
    own = np.array(image.GetDirection(), dtype=float).reshape(3, 3)
    if not np.allclose(own, direction, atol=1e-3):
        warnings.append(
            f"{path.name}: the orientation override {orientation.upper()} replaces the file's own "
            f"axes ({direction_code(own)}); if the file was right, the picture is now mirrored or "
            "turned"
        )
    image.SetDirection(tuple(float(x) for x in direction.ravel()))


def _check_geometry(image: Any, path: Path) -> None:
    """Spacing every format passes on (DICOM included) and a direction matrix that is a rotation
    (perhaps mirrored): a sheared or degenerate one cannot be drawn faithfully."""
    scan_formats.check_spacing(path, image.GetSpacing(), "")
    d = np.array(image.GetDirection(), dtype=float).reshape(3, 3)
    if not np.isfinite(d).all() or not np.allclose(d.T @ d, np.eye(3), atol=1e-3):
        cols = d / np.maximum(np.linalg.norm(d, axis=0), 1e-12)
        angles = (
            [
                float(np.degrees(np.arccos(np.clip(abs(cols[:, i] @ cols[:, j]), 0, 1))))
                for i, j in ((0, 1), (0, 2), (1, 2))
            ]
            if np.isfinite(d).all()
            else []
        )
        how = f" (its axes meet at {min(angles):.3g} degrees, not 90)" if angles else ""
        raise _scan_error(
            path,
            f"has a sheared or damaged direction matrix{how}: the voxels are not boxes; "
            "resample the scan onto a regular grid first",
        )


def _replace_non_finite(image: Any, path: Path, warnings: list) -> tuple:
    """(image, its array view) with NaN/Inf voxels set to the lowest finite value (a warning says
    how many); ScanError when nothing is finite."""
    sitk = _sitk()
    arr = sitk.GetArrayViewFromImage(image)
    if arr.dtype.kind == "f":
        bad = ~np.isfinite(arr)
        nbad = int(np.count_nonzero(bad))
        if nbad:
            if nbad == arr.size:
                raise _scan_error(path, "holds only NaN/Inf values: nothing to show")
            finite_min = float(np.min(arr[~bad]))
            fixed = sitk.GetArrayFromImage(image)
            fixed[bad] = finite_min
            new = sitk.GetImageFromArray(fixed)
            new.CopyInformation(image)
            image = new
            warnings.append(
                f"{path.name}: {nbad} NaN/Inf voxels ({100.0 * nbad / arr.size:.2g}%) "
                f"were treated as the lowest value ({finite_min:g})"
            )
            arr = sitk.GetArrayViewFromImage(image)
    return image, arr


def _as_3d_scalar(image, path):
    sitk = _sitk()
    dim = image.GetDimension()
    size = list(image.GetSize())
    if image.GetNumberOfComponentsPerPixel() != 1:
        raise _scan_error(
            path,
            f"has {image.GetNumberOfComponentsPerPixel()} values per voxel "
            "(a colour or vector image); a scalar 3D scan is needed",
        )
    if dim == 4:
        if size[3] == 1:
            return sitk.Extract(image, size[:3] + [0], [0, 0, 0, 0])
        raise _scan_error(
            path,
            f"is a 4D series ({'x'.join(map(str, size))}: {size[3]} volumes); "
            "save the time point you want as a 3D file",
        )
    if dim == 2 or (dim == 3 and min(size) < 2):
        raise _scan_error(path, f"is a 2D image ({'x'.join(map(str, size))}); a 3D volume is needed")
    if dim == 3 and min(size) < 4:
        axis = "xyz"[size.index(min(size))]
        raise _scan_error(
            path,
            f"is only {min(size)} voxels thick along {axis} ({'x'.join(map(str, size))}); "
            "the shading gradients need at least 4",
        )
    if dim != 3:
        raise _scan_error(path, f"has {dim} dimensions; a 3D volume is needed")
    return image
