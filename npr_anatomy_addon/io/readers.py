# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading scans with SimpleITK, with clear messages for bad input.

This is the first step of the one-way flow: file -> :class:`Scan` (a 3D SimpleITK image in LPS patient
coordinates plus what we learnt about it). Nothing here touches Blender.
"""

from __future__ import annotations

import errno
import math
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScanError
from . import dicom
from . import headers as scan_formats
from .headers import itk_message

# File name endings the importer offers (lower case). A folder is read as a DICOM series.
SCAN_EXTENSIONS = (".mhd", ".mha", ".nrrd", ".nhdr", ".nii", ".nii.gz", ".dcm", ".ima")
FILE_FILTER = ";".join("*" + e for e in SCAN_EXTENSIONS)

# Axis letters of an orientation code: the patient direction an index axis points towards, in
# LPS patient coordinates (DICOM/ITK): +x = Left, +y = Posterior, +z = Superior.
_AXIS_LETTERS: dict[str, tuple[float, ...]] = {
    "L": (1.0, 0.0, 0.0), "R": (-1.0, 0.0, 0.0),
    "P": (0.0, 1.0, 0.0), "A": (0.0, -1.0, 0.0),
    "S": (0.0, 0.0, 1.0), "I": (0.0, 0.0, -1.0),
}

# Voxels used for the intensity statistics (percentiles, modality guess): a deterministic stride
# sample keeps the cost flat for 512^3 scans.
_STATS_SAMPLE = 4_000_000


def _sitk():
    return scan_formats.itk()


def has_scan_extension(path: str | os.PathLike[str]) -> bool:
    name = os.fspath(path).lower()
    return any(name.endswith(e) for e in SCAN_EXTENSIONS)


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


# --------------------------------------------------------------------------------------------
# Before decoding: the path, the header's promises, the memory it needs
# --------------------------------------------------------------------------------------------

# Peak bytes per voxel of an import besides the scan's own values (measured on CThead, 7.4 M voxels:
# 65 B/voxel, 91 with a 3D filter): the float32 density, the gradient image and its numpy copy, normals,
# masks and the grids' copies for the writer.
BYTES_PER_VOXEL = 64
BYTES_PER_VOXEL_FILTERED = 32


def default_memory_limit() -> int:
    """Three quarters of this machine's memory (16 GB when the system does not say)."""
    try:
        return int(0.75 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return 16 << 30


def check_memory(path: Path, voxels: int, value_bytes: int, size: tuple, limit: float = 0,
                 filtered: bool = False) -> None:
    """ScanError when importing ``voxels`` would need more memory than ``limit`` bytes (0: automatic)."""
    limit = limit or default_memory_limit()
    need = voxels * (value_bytes + BYTES_PER_VOXEL + (BYTES_PER_VOXEL_FILTERED if filtered else 0))
    if need > limit:
        raise _scan_error(path, f"is too large to import: {'x'.join(map(str, size))} voxels need about "
                          f"{need / 1e9:.3g} GB of memory, above the limit of {limit / 1e9:.3g} GB; raise the limit "
                          "(add-on preferences: Memory limit, or --memory-limit GB) or crop/downsample the scan")


def check_path(path: Path) -> None:
    """Regular files and folders only: a FIFO or device would block the reader forever."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise _scan_error(path, "is a broken symbolic link (its target does not exist)") from None
        raise _scan_error(path, "file not found") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise _scan_error(path, "is a symbolic link loop (it points back to itself)") from None
        raise _scan_error(path, f"cannot be opened ({exc.strerror or exc})") from None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        raise _scan_error(path, "is not a regular file or folder (a pipe, socket or device): it cannot be "
                          "read as a scan")
    if not os.access(path, os.R_OK):
        raise _scan_error(path, "cannot be read (permission denied)")



# Format by content, for files whose name says another (a MetaImage called .dcm).
_MAGIC = ((b"NRRD000", "NRRD", "NrrdImageIO"), (b"ObjectType", "MetaImage", "MetaImageIO"),
          (b"NDims", "MetaImage", "MetaImageIO"))
_BY_SUFFIX = {".mhd": "MetaImage", ".mha": "MetaImage", ".nrrd": "NRRD", ".nhdr": "NRRD", ".nii": "NIfTI",
              ".gz": "NIfTI", ".dcm": "DICOM", ".ima": "DICOM"}


def file_format(path: Path) -> tuple[str, str]:
    """(format, ITK ImageIO name or "") of a scan file, from its contents first and its name second."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(352)
    except OSError as exc:
        raise _scan_error(path, f"cannot be opened ({exc.strerror or exc})") from None
    if head[128:132] == b"DICM":
        return "DICOM", ""
    for magic, fmt, io in _MAGIC:
        if head.lstrip().startswith(magic):
            return fmt, io
    if head[:2] == b"\x1f\x8b" or head[:4] in (b"\x5c\x01\x00\x00", b"\x00\x00\x01\x5c",
                                                b"\x1c\x02\x00\x00", b"\x00\x00\x02\x1c"):
        return "NIfTI", "NiftiImageIO"
    return _BY_SUFFIX.get(path.suffix.lower(), ""), ""


def read_file(path: Path, memory_limit: float = 0, filtered: bool = False) -> tuple[Any, list]:
    """(image, warnings) of a single-file scan, after its header and pixel data are checked."""
    sitk = _sitk()
    fmt, io = file_format(path)
    warnings = []
    named = _BY_SUFFIX.get(path.suffix.lower())
    if io and named and named != fmt:
        warnings.append(f"{path.name}: is a {fmt} file although its name says {named}; read as {fmt}")
    layout = None
    if fmt == "MetaImage":
        layout = scan_formats.metaimage(path)
    elif fmt == "NRRD":
        layout = scan_formats.nrrd(path)
    if layout is not None:   # checked before ITK opens anything (it reads detached data early)
        scan_formats.check_sizes(layout)
        check_memory(path, layout.voxels, layout.value_bytes, layout.size, memory_limit, filtered)
        warnings += scan_formats.check_data(layout)
    reader = sitk.ImageFileReader()
    reader.SetFileName(os.fspath(path))
    if io:
        reader.SetImageIO(io)
    try:
        reader.ReadImageInformation()
    except RuntimeError as exc:
        if io == "NiftiImageIO" and path.name.lower().endswith(".gz"):
            scan_formats.check_stream(path, "gzip")   # a damaged stream says so, not "not NIfTI"
        raise _unreadable(path, exc, fmt) from None
    size = tuple(int(s) for s in reader.GetSize())
    layout = scan_formats.nifti(path, reader) if fmt == "NIfTI" else None
    if layout is not None:
        scan_formats.check_sizes(layout)
    check_memory(path, math.prod(size), _value_bytes(reader), size, memory_limit, filtered)
    if layout is not None:
        warnings += scan_formats.check_data(layout)
    try:
        return reader.Execute(), warnings
    except RuntimeError as exc:
        raise _unreadable(path, exc, fmt) from None
    except MemoryError:
        raise _scan_error(path, "ran out of memory while reading; raise the memory available or crop the "
                          "scan") from None


def _value_bytes(reader: Any) -> int:
    sitk = _sitk()
    probe = sitk.Image([1] * 2, reader.GetPixelID(), reader.GetNumberOfComponents())
    return int(sitk.GetArrayViewFromImage(probe).nbytes)


def _unreadable(path: Path, exc: Exception, fmt: str) -> Exception:
    text = str(exc)
    if "Could not create IO object" in text or "Unable to determine ImageIO" in text:
        if has_scan_extension(path) or fmt:
            return _scan_error(path, f"could not be read: its contents are not a valid {fmt or 'scan'} file "
                               "(damaged, or not a scan)")
        return _scan_error(path, "is not a scan format SimpleITK can read (supported: "
                           + ", ".join(SCAN_EXTENSIONS) + ", DICOM folders)")
    return _scan_error(path, f"could not be read: {itk_message(exc)}")


def _read_dicom(folder: Path, series_id: str, memory_limit: float, filtered: bool) -> tuple:
    files, series_id, modality = dicom.read_folder(os.fspath(folder), series_id)
    reader = _sitk().ImageFileReader()
    reader.SetFileName(files[0])
    reader.ReadImageInformation()
    size = tuple(int(s) for s in reader.GetSize()[:2]) + (len(files),)
    check_memory(folder, math.prod(size), _value_bytes(reader), size, memory_limit, filtered)
    return dicom.read_files(os.fspath(folder), series_id, files), series_id, modality


# --------------------------------------------------------------------------------------------

def read_scan(path: str | os.PathLike[str], series_id: str = "", orientation: str = "", memory_limit: float = 0,
              filtered: bool = False) -> Scan:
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
        image, series_id, modality = _read_dicom(path, series_id, memory_limit, filtered)
    elif file_format(path)[0] == "DICOM":
        image, series_id, modality = _read_dicom(path.parent, series_id, memory_limit, filtered)
        path = path.parent
    else:
        image, warnings = read_file(path, memory_limit, filtered)

    image = _as_3d_scalar(image, path)
    _check_geometry(image, path)

    if orientation:
        try:
            direction = orientation_direction(orientation)
        except ValueError as exc:
            raise _scan_error(path, str(exc)) from None
        own = np.array(image.GetDirection(), dtype=float).reshape(3, 3)
        if not np.allclose(own, direction, atol=1e-3):
            warnings.append(f"{path.name}: the orientation override {orientation.upper()} replaces the file's own "
                            f"axes ({direction_code(own)}); if the file was right, the picture is now mirrored or "
                            "turned")
        image.SetDirection(tuple(float(x) for x in direction.ravel()))

    image, arr = _replace_non_finite(image, path, warnings)
    sample = _stats_sample(arr)
    vmin, vmax = float(arr.min()), float(arr.max())
    if vmin == vmax:
        raise _scan_error(path, f"all voxels have the same value ({vmin:g}): nothing to show")

    # Hounsfield units: DICOM CT, or data whose air sits near -1000 (no uncalibrated scanner stores
    # negative values there).
    calibrated = modality == "CT" or (float(np.percentile(sample, 0.5)) <= -500.0 and vmin >= -3100)
    return Scan(image=image, path=os.fspath(path), series_id=series_id, calibrated_hu=calibrated,
                modality=modality or ("CT" if calibrated else ""), value_min=vmin, value_max=vmax,
                warnings=warnings)


def _check_geometry(image: Any, path: Path) -> None:
    """Spacing every format passes on (DICOM included) and a direction matrix that is a rotation
    (perhaps mirrored): a sheared or degenerate one cannot be drawn faithfully."""
    scan_formats.check_spacing(path, image.GetSpacing(), "")
    d = np.array(image.GetDirection(), dtype=float).reshape(3, 3)
    if not np.isfinite(d).all() or not np.allclose(d.T @ d, np.eye(3), atol=1e-3):
        cols = d / np.maximum(np.linalg.norm(d, axis=0), 1e-12)
        angles = [float(np.degrees(np.arccos(np.clip(abs(cols[:, i] @ cols[:, j]), 0, 1))))
                  for i, j in ((0, 1), (0, 2), (1, 2))] if np.isfinite(d).all() else []
        how = f" (its axes meet at {min(angles):.3g} degrees, not 90)" if angles else ""
        raise _scan_error(path, f"has a sheared or damaged direction matrix{how}: the voxels are not boxes; "
                          "resample the scan onto a regular grid first")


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
            warnings.append(f"{path.name}: {nbad} NaN/Inf voxels ({100.0 * nbad / arr.size:.2g}%) "
                            f"were treated as the lowest value ({finite_min:g})")
            arr = sitk.GetArrayViewFromImage(image)
    return image, arr


def _stats_sample(arr: np.ndarray) -> np.ndarray:
    flat = arr.reshape(-1)
    step = max(1, flat.size // _STATS_SAMPLE)
    return flat[::step]


def stats_sample(scan: Scan) -> np.ndarray:
    return _stats_sample(_sitk().GetArrayViewFromImage(scan.image))


def _as_3d_scalar(image, path):
    sitk = _sitk()
    dim = image.GetDimension()
    size = list(image.GetSize())
    if image.GetNumberOfComponentsPerPixel() != 1:
        raise _scan_error(path, f"has {image.GetNumberOfComponentsPerPixel()} values per voxel "
                          "(a colour or vector image); a scalar 3D scan is needed")
    if dim == 4:
        if size[3] == 1:
            return sitk.Extract(image, size[:3] + [0], [0, 0, 0, 0])
        raise _scan_error(path, f"is a 4D series ({'x'.join(map(str, size))}: {size[3]} volumes); "
                          "save the time point you want as a 3D file")
    if dim == 2 or (dim == 3 and min(size) < 2):
        raise _scan_error(path, f"is a 2D image ({'x'.join(map(str, size))}); a 3D volume is needed")
    if dim == 3 and min(size) < 4:
        axis = "xyz"[size.index(min(size))]
        raise _scan_error(path, f"is only {min(size)} voxels thick along {axis} ({'x'.join(map(str, size))}); "
                          "the shading gradients need at least 4")
    if dim != 3:
        raise _scan_error(path, f"has {dim} dimensions; a 3D volume is needed")
    return image
