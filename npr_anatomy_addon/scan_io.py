# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading scans with SimpleITK, with clear messages for bad input.

This is the first step of the one-way flow: file -> :class:`Scan` (a 3D SimpleITK image in LPS patient
coordinates plus what we learnt about it). Nothing here touches Blender.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

# File name endings the importer offers (lower case). A folder is read as a DICOM series.
SCAN_EXTENSIONS = (".mhd", ".mha", ".nrrd", ".nhdr", ".nii", ".nii.gz", ".dcm", ".ima")
FILE_FILTER = ";".join("*" + e for e in SCAN_EXTENSIONS)

# Axis letters of an orientation code: the patient direction an index axis points towards, in
# LPS patient coordinates (DICOM/ITK): +x = Left, +y = Posterior, +z = Superior.
_AXIS_LETTERS = {
    "L": (1.0, 0.0, 0.0), "R": (-1.0, 0.0, 0.0),
    "P": (0.0, 1.0, 0.0), "A": (0.0, -1.0, 0.0),
    "S": (0.0, 0.0, 1.0), "I": (0.0, 0.0, -1.0),
}

# Voxels used for the intensity statistics (percentiles, modality guess): a deterministic stride
# sample keeps the cost flat for 512^3 scans.
_STATS_SAMPLE = 4_000_000


def _sitk():
    import SimpleITK as sitk  # imported lazily: the add-on registers before the wheel is needed

    return sitk


def has_scan_extension(path: str) -> bool:
    name = os.fspath(path).lower()
    return any(name.endswith(e) for e in SCAN_EXTENSIONS)


@dataclass
class Scan:
    """A 3D scan in patient (LPS) coordinates, ready to be normalised."""

    image: object  # SimpleITK.Image, scalar, 3D
    path: str
    series_id: str = ""
    calibrated_hu: bool = False  # values are Hounsfield units (CT)
    modality: str = ""
    value_min: float = 0.0
    value_max: float = 0.0
    warnings: list[str] = field(default_factory=list)

    @property
    def size(self) -> tuple[int, int, int]:
        return tuple(int(s) for s in self.image.GetSize())

    @property
    def spacing(self) -> tuple[float, float, float]:
        return tuple(float(s) for s in self.image.GetSpacing())


def _scan_error(path, problem):
    from .errors import ScanError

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


# --------------------------------------------------------------------------------------------
# DICOM series
# --------------------------------------------------------------------------------------------

def list_dicom_series(folder: str) -> list[tuple[str, int, str]]:
    """The DICOM series in ``folder``: ``(series_id, number_of_files, description)``, largest first."""
    sitk = _sitk()
    folder = os.fspath(folder)
    ids = sitk.ImageSeriesReader.GetGDCMSeriesIDs(folder) or ()
    out = []
    for sid in ids:
        files = sitk.ImageSeriesReader.GetGDCMSeriesFileNames(folder, sid)
        desc = ""
        try:
            r = sitk.ImageFileReader()
            r.SetFileName(files[0])
            r.ReadImageInformation()
            for tag in ("0008|103e", "0008|0060"):
                if r.HasMetaDataKey(tag):
                    desc = (desc + " " + r.GetMetaData(tag).strip()).strip()
        except RuntimeError:
            pass
        out.append((sid, len(files), desc))
    out.sort(key=lambda t: (-t[1], t[0]))
    return out


def _read_dicom_folder(folder: str, series_id: str):
    sitk = _sitk()
    series = list_dicom_series(folder)
    if not series:
        raise _scan_error(folder, "no DICOM series found in this folder (it holds no readable DICOM files)")
    if series_id:
        ids = [s[0] for s in series]
        if series_id not in ids:
            raise _scan_error(folder, f"DICOM series {series_id!r} is not in this folder; it holds: "
                              + ", ".join(f"{s[0]} ({s[1]} files)" for s in series))
    else:
        series_id = series[0][0]
    files = sitk.ImageSeriesReader.GetGDCMSeriesFileNames(folder, series_id)
    if len(files) < 2:
        raise _scan_error(folder, f"DICOM series {series_id!r} has only {len(files)} slice; "
                          "a 3D volume needs at least 2")
    reader = sitk.ImageSeriesReader()
    reader.SetFileNames(files)
    reader.MetaDataDictionaryArrayUpdateOn()
    try:
        image = reader.Execute()
    except RuntimeError as exc:
        raise _scan_error(folder, f"DICOM series {series_id!r} could not be read: {_itk_message(exc)}") from None
    modality = ""
    try:
        if reader.HasMetaDataKey(0, "0008|0060"):
            modality = reader.GetMetaData(0, "0008|0060").strip().upper()
    except RuntimeError:
        pass
    return image, series_id, modality


# --------------------------------------------------------------------------------------------
# Header checks that ITK does not do well (its messages are long and cryptic)
# --------------------------------------------------------------------------------------------

_MET_TYPES = {
    "MET_CHAR": 1, "MET_UCHAR": 1, "MET_SHORT": 2, "MET_USHORT": 2, "MET_INT": 4, "MET_UINT": 4,
    "MET_LONG": 4, "MET_ULONG": 4, "MET_LONG_LONG": 8, "MET_ULONG_LONG": 8, "MET_FLOAT": 4, "MET_DOUBLE": 8,
}
_NRRD_TYPES = {
    "signed char": 1, "int8": 1, "int8_t": 1, "uchar": 1, "unsigned char": 1, "uint8": 1, "uint8_t": 1,
    "short": 2, "short int": 2, "signed short": 2, "signed short int": 2, "int16": 2, "int16_t": 2,
    "ushort": 2, "unsigned short": 2, "unsigned short int": 2, "uint16": 2, "uint16_t": 2,
    "int": 4, "signed int": 4, "int32": 4, "int32_t": 4, "uint": 4, "unsigned int": 4, "uint32": 4,
    "uint32_t": 4, "longlong": 8, "long long": 8, "int64": 8, "int64_t": 8, "ulonglong": 8,
    "unsigned long long": 8, "uint64": 8, "uint64_t": 8, "float": 4, "double": 8,
}


def _read_header_text(path: Path, limit=65536) -> str:
    with open(path, "rb") as fh:
        return fh.read(limit).decode("latin-1", errors="replace")


def _check_data_file_size(header: Path, data: Path, sizes, nbytes_per_value, ncomp, what: str):
    if not data.exists():
        raise _scan_error(header, f"its data file {data.name} is missing (looked in {data.parent})")
    expected = int(np.prod(sizes)) * nbytes_per_value * ncomp
    actual = data.stat().st_size
    if actual < expected:
        raise _scan_error(data, f"is truncated: it holds {actual} bytes but the header {header.name} "
                          f"({what}) needs {expected}")


def _precheck_metaimage(path: Path):
    text = _read_header_text(path)
    fields = {}
    for line in text.splitlines():
        if "=" in line:
            k, v = line.split("=", 1)
            fields[k.strip()] = v.strip()
            if k.strip() == "ElementDataFile":
                break
    try:
        sizes = [int(x) for x in fields["DimSize"].split()]
    except (KeyError, ValueError):
        raise _scan_error(path, "is not a valid MetaImage header (no readable DimSize)") from None
    if fields.get("CompressedData", "False").lower() == "true":
        return  # sizes of compressed data are checked by ITK while decompressing
    etype = fields.get("ElementType", "")
    ncomp = int(fields.get("ElementNumberOfChannels", "1") or 1)
    datafile = fields.get("ElementDataFile", "")
    if etype not in _MET_TYPES or not datafile or datafile.upper() == "LOCAL":
        return
    if datafile.upper().startswith("LIST") or "%" in datafile:
        return  # slice lists: left to ITK
    _check_data_file_size(path, path.parent / datafile, sizes, _MET_TYPES[etype], ncomp,
                          f"DimSize {'x'.join(map(str, sizes))}, {etype}")


def _precheck_nrrd(path: Path):
    text = _read_header_text(path)
    fields = {}
    for line in text.splitlines():
        if not line.strip():
            break
        if ":" in line and not line.startswith("#"):
            k, v = line.split(":", 1)
            fields[k.strip().lower()] = v.strip().lstrip("=").strip()
    datafile = fields.get("data file") or fields.get("datafile")
    if not datafile or fields.get("encoding", "raw") != "raw" or "%" in datafile or datafile.upper() == "LIST":
        return
    try:
        sizes = [int(x) for x in fields["sizes"].split()]
    except (KeyError, ValueError):
        raise _scan_error(path, "is not a valid NRRD header (no readable 'sizes')") from None
    ntype = fields.get("type", "").lower()
    if ntype not in _NRRD_TYPES:
        return
    _check_data_file_size(path, path.parent / datafile, sizes, _NRRD_TYPES[ntype], 1,
                          f"sizes {'x'.join(map(str, sizes))}, {ntype}")


def _itk_message(exc: Exception) -> str:
    """The useful sentence from an ITK exception (they carry file/line noise)."""
    text = str(exc)
    m = re.findall(r"(?:Description|ERROR):\s*(.+)", text)
    msg = (m[-1] if m else text.strip().splitlines()[-1] if text.strip() else repr(exc)).strip()
    return msg[:300]


_FORMAT_NAMES = {".mhd": "MetaImage", ".mha": "MetaImage", ".nrrd": "NRRD", ".nhdr": "NRRD",
                 ".nii": "NIfTI", ".gz": "NIfTI", ".dcm": "DICOM", ".ima": "DICOM"}


def _read_file(path: Path):
    sitk = _sitk()
    lower = path.name.lower()
    if lower.endswith(".mhd"):
        _precheck_metaimage(path)
    elif lower.endswith(".nhdr"):
        _precheck_nrrd(path)
    try:
        return sitk.ReadImage(os.fspath(path))
    except RuntimeError as exc:
        msg = _itk_message(exc)
        if "Could not create IO object" in str(exc) or "Unable to determine ImageIO" in str(exc):
            if has_scan_extension(path):
                kind = _FORMAT_NAMES.get(path.suffix.lower(), "scan")
                raise _scan_error(path, f"could not be read: its contents are not a valid {kind} file "
                                        "(damaged, or not a scan)") from None
            msg = ("is not a scan format SimpleITK can read (supported: " + ", ".join(SCAN_EXTENSIONS)
                   + ", DICOM folders)")
            raise _scan_error(path, msg) from None
        raise _scan_error(path, f"could not be read: {msg}") from None


# --------------------------------------------------------------------------------------------

def read_scan(path: str, series_id: str = "", orientation: str = "") -> Scan:
    """Read a scan file or DICOM folder into a :class:`Scan`.

    ``orientation``: empty to trust the file, or a 3-letter code (``"LPI"``: index x runs to the patient's
    left, y to posterior, z to inferior) for files whose direction metadata is missing or wrong.
    Raises :class:`~.errors.ScanError` with a message naming the file and the problem.
    """
    path = Path(os.fspath(path)).expanduser()
    if not path.exists():
        raise _scan_error(path, "file not found")
    if not os.access(path, os.R_OK):
        raise _scan_error(path, "cannot be read (permission denied)")

    modality = ""
    if path.is_dir():
        image, series_id, modality = _read_dicom_folder(os.fspath(path), series_id)
    elif path.suffix.lower() in (".dcm", ".ima") or _looks_like_dicom(path):
        image, series_id, modality = _read_dicom_folder(os.fspath(path.parent), series_id)
        path = path.parent
    else:
        image = _read_file(path)

    image = _as_3d_scalar(image, path)

    warnings: list[str] = []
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


def _looks_like_dicom(path: Path) -> bool:
    if path.suffix:
        return False
    try:
        with open(path, "rb") as fh:
            fh.seek(128)
            return fh.read(4) == b"DICM"
    except OSError:
        return False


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
    if dim != 3:
        raise _scan_error(path, f"has {dim} dimensions; a 3D volume is needed")
    return image
