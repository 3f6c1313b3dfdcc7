# SPDX-License-Identifier: GPL-3.0-or-later
"""A scan file or DICOM folder before and while it is decoded: the names the importer offers, the path
checked (a pipe or device would block the reader), its format by content, the memory an import of it
needs, and the file read with SimpleITK after its header and pixel data are checked (``headers``,
``pixel_data``). No Blender.
"""

from __future__ import annotations

import errno
import math
import os
import stat
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

from ..core.errors import ScanError
from . import dicom, headers, pixel_data
from .headers import itk, itk_message

# File name endings the importer offers (lower case). A folder is read as a DICOM series.
SCAN_EXTENSIONS = (".mhd", ".mha", ".nrrd", ".nhdr", ".nii", ".nii.gz", ".dcm", ".ima")
FILE_FILTER = ";".join("*" + e for e in SCAN_EXTENSIONS)


def has_scan_extension(path: str | os.PathLike[str]) -> bool:
    name = os.fspath(path).lower()
    return any(name.endswith(e) for e in SCAN_EXTENSIONS)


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


def check_memory(
    path: Path, voxels: int, value_bytes: int, size: tuple, limit: float = 0, filtered: bool = False
) -> None:
    """ScanError when importing ``voxels`` would need more memory than ``limit`` bytes (0: automatic)."""
    limit = limit or default_memory_limit()
    need = voxels * (value_bytes + BYTES_PER_VOXEL + (BYTES_PER_VOXEL_FILTERED if filtered else 0))
    if need > limit:
        raise ScanError(
            path,
            f"is too large to import: {'x'.join(map(str, size))} voxels need about "
            f"{need / 1e9:.3g} GB of memory, above the limit of {limit / 1e9:.3g} GB; raise the limit "
            "(add-on preferences: Memory limit, or --memory-limit GB) or crop/downsample the scan",
        )


def check_path(path: Path) -> None:
    """Regular files and folders only: a FIFO or device would block the reader forever."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise ScanError(path, "is a broken symbolic link (its target does not exist)") from None
        raise ScanError(path, "file not found") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ScanError(path, "is a symbolic link loop (it points back to itself)") from None
        raise ScanError(path, f"cannot be opened ({exc.strerror or exc})") from None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        raise ScanError(path, "is not a regular file or folder (a pipe, socket or device): it cannot be read as a scan")
    if not os.access(path, os.R_OK):
        raise ScanError(path, "cannot be read (permission denied)")


# Format by content, for files whose name says another (a MetaImage called .dcm).
_MAGIC = (
    (b"NRRD000", "NRRD", "NrrdImageIO"),
    (b"ObjectType", "MetaImage", "MetaImageIO"),
    (b"NDims", "MetaImage", "MetaImageIO"),
)
_BY_SUFFIX = {
    ".mhd": "MetaImage",
    ".mha": "MetaImage",
    ".nrrd": "NRRD",
    ".nhdr": "NRRD",
    ".nii": "NIfTI",
    ".gz": "NIfTI",
    ".dcm": "DICOM",
    ".ima": "DICOM",
}


def file_format(path: Path) -> tuple[str, str]:
    """(format, ITK ImageIO name or "") of a scan file, from its contents first and its name second."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(352)
    except OSError as exc:
        raise ScanError(path, f"cannot be opened ({exc.strerror or exc})") from None
    if head[128:132] == b"DICM":
        return "DICOM", ""
    for magic, fmt, io in _MAGIC:
        if head.lstrip().startswith(magic):
            return fmt, io
    if head[:2] == b"\x1f\x8b" or head[:4] in (
        b"\x5c\x01\x00\x00",
        b"\x00\x00\x01\x5c",
        b"\x1c\x02\x00\x00",
        b"\x00\x00\x02\x1c",
    ):
        return "NIfTI", "NiftiImageIO"
    return _BY_SUFFIX.get(path.suffix.lower(), ""), ""


def read_file(path: Path, memory_limit: float = 0, filtered: bool = False) -> tuple[Any, list]:
    """(image, warnings) of a single-file scan, after its header and pixel data are checked."""
    sitk = itk()
    fmt, io = file_format(path)
    warnings = []
    named = _BY_SUFFIX.get(path.suffix.lower())
    if io and named and named != fmt:
        warnings.append(f"{path.name}: is a {fmt} file although its name says {named}; read as {fmt}")
    layout, checked = None, None
    if fmt == "MetaImage":
        layout = headers.metaimage(path)
    elif fmt == "NRRD":
        layout = headers.nrrd(path)
    if layout is not None:  # sized before ITK opens anything (it reads detached data early)
        pixel_data.check_sizes(layout)
        check_memory(path, layout.voxels, layout.value_bytes, layout.size, memory_limit, filtered)
        checked = _checking(layout)
    reader = sitk.ImageFileReader()
    reader.SetFileName(os.fspath(path))
    if io:
        reader.SetImageIO(io)
    try:
        reader.ReadImageInformation()
    except RuntimeError as exc:
        _checked(checked)  # a damaged stream says so, not what ITK made of it
        if io == "NiftiImageIO" and path.name.lower().endswith(".gz"):
            pixel_data.check_stream(path, "gzip")  # a damaged stream says so, not "not NIfTI"
        raise _unreadable(path, exc, fmt) from None
    size = tuple(int(s) for s in reader.GetSize())
    layout = headers.nifti(path, reader) if fmt == "NIfTI" else layout
    if fmt == "NIfTI" and layout is not None:
        pixel_data.check_sizes(layout)
    check_memory(path, math.prod(size), _value_bytes(reader), size, memory_limit, filtered)
    if fmt == "NIfTI" and layout is not None:
        checked = _checking(layout)
    try:
        image = reader.Execute()
    except RuntimeError as exc:
        _checked(checked)
        raise _unreadable(path, exc, fmt) from None
    except MemoryError:
        _checked(checked)
        raise ScanError(path, "ran out of memory while reading; raise the memory available or crop the scan") from None
    return image, warnings + _checked(checked)


def _checking(layout: Any) -> Future:
    """``pixel_data.check_data(layout)`` on a thread of its own: a compressed stream is decoded there while ITK
    decodes it for the image (both let go of the GIL: two cores at once); its error wins over ITK's."""
    pool = ThreadPoolExecutor(1, thread_name_prefix="npr-anatomy-check")
    try:
        return pool.submit(pixel_data.check_data, layout)
    finally:
        pool.shutdown(wait=False)


def _checked(checked: Future | None) -> list:
    """The warnings of a :func:`_checking` (ScanError: the pixel data is missing, short or damaged)."""
    return [] if checked is None else checked.result()


def _value_bytes(reader: Any) -> int:
    sitk = itk()
    probe = sitk.Image([1] * 2, reader.GetPixelID(), reader.GetNumberOfComponents())
    return int(sitk.GetArrayViewFromImage(probe).nbytes)


def _unreadable(path: Path, exc: Exception, fmt: str) -> Exception:
    text = str(exc)
    if "Could not create IO object" in text or "Unable to determine ImageIO" in text:
        if has_scan_extension(path) or fmt:
            return ScanError(
                path, f"could not be read: its contents are not a valid {fmt or 'scan'} file (damaged, or not a scan)"
            )
        return ScanError(
            path,
            "is not a scan format SimpleITK can read (supported: " + ", ".join(SCAN_EXTENSIONS) + ", DICOM folders)",
        )
    return ScanError(path, f"could not be read: {itk_message(exc)}")


def read_dicom(folder: Path, series_id: str, memory_limit: float, filtered: bool) -> tuple:
    files, series_id, modality = dicom.read_folder(os.fspath(folder), series_id)
    reader = itk().ImageFileReader()
    reader.SetFileName(files[0])
    reader.ReadImageInformation()
    size = tuple(int(s) for s in reader.GetSize()[:2]) + (len(files),)
    check_memory(folder, math.prod(size), _value_bytes(reader), size, memory_limit, filtered)
    return dicom.read_files(os.fspath(folder), series_id, files), series_id, modality
