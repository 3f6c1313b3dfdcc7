# SPDX-License-Identifier: GPL-3.0-or-later
"""DICOM folders: the series they hold, and a series' slices checked before they are stacked.

GDCM (through SimpleITK) sorts a series' slices by position and stacks them; a damaged slice is left
out without a word, and slices all at one position get an invented 1 mm spacing. So the slice
positions are checked here first: files that look like DICOM but belong to no readable series,
duplicate positions, gaps, and slices of other orientations are errors naming the files.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..core.errors import ScanError
from . import headers as scan_formats
from .headers import itk_message


def _sitk() -> Any:
    return scan_formats.itk()


def list_series(folder: str) -> list[tuple[str, int, str]]:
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


def has_dicom_magic(path: str) -> bool:
    """A DICOM Part 10 file: "DICM" after the 128-byte preamble."""
    if not os.path.isfile(path):  # a pipe or device in the folder would block the read
        return False
    try:
        with open(path, "rb") as fh:
            fh.seek(128)
            return fh.read(4) == b"DICM"
    except OSError:
        return False


def _tags(path: str) -> dict:
    r = _sitk().ImageFileReader()
    r.SetFileName(path)
    r.ReadImageInformation()
    return {k: r.GetMetaData(k).strip() for k in ("0020|0032", "0020|0037", "0008|0060") if r.HasMetaDataKey(k)}


def _readable(path: str) -> bool:
    """GDCM reads the file, pixels included (it skips, in a series, one it cannot)."""
    r = _sitk().ImageFileReader()
    r.SetFileName(path)
    try:
        r.Execute()
    except RuntimeError:
        return False
    return True


def _named(series_id: str) -> str:
    return f"series {series_id!r}" if series_id else "the series"


def _vector(text: str) -> np.ndarray | None:
    try:
        values = np.array([float(v) for v in text.split("\\")], dtype=float)
    except ValueError:
        return None
    return values if np.isfinite(values).all() else None


def check_slices(folder: str, series_id: str, files: list) -> str:
    """ScanError unless the slices form one evenly spaced stack; returns the series' modality tag."""
    _check_strays(folder, series_id, files)
    positions, normal, modality = [], None, ""
    for f in files:
        try:
            tags = _tags(f)
        except RuntimeError:
            raise ScanError(f, "this DICOM slice cannot be read (damaged or truncated)") from None
        modality = modality or tags.get("0008|0060", "").upper()
        ipp, iop = _vector(tags.get("0020|0032", "")), _vector(tags.get("0020|0037", ""))
        if ipp is None or iop is None or len(ipp) != 3 or len(iop) != 6:
            return modality  # no patient geometry (secondary capture): GDCM's order is all there is
        n = np.cross(iop[:3], iop[3:])
        if normal is None:
            normal = n
        elif not np.allclose(n, normal, atol=1e-3):
            raise ScanError(
                f,
                f"this slice is tilted against the other slices of {_named(series_id)} "
                "(another orientation): the slices do not form one volume",
            )
        positions.append((float(ipp @ normal), os.path.basename(f)))
    _check_spacing(folder, series_id, sorted(positions))
    return modality


def _check_strays(folder: str, series_id: str, files: list) -> None:
    """ScanError when DICOM files of the folder that belong to no other series cannot be read (the series
    would have a hole)."""
    names = {os.path.basename(f) for f in files}
    stray = sorted(n for n in os.listdir(folder) if n not in names and has_dicom_magic(os.path.join(folder, n)))
    if stray:  # files of the folder's other series are fine; the rest must read on their own
        others = {
            os.path.basename(f)
            for sid in (_sitk().ImageSeriesReader.GetGDCMSeriesIDs(folder) or ())
            if sid != series_id
            for f in _sitk().ImageSeriesReader.GetGDCMSeriesFileNames(folder, sid)
        }
        stray = [n for n in stray if n not in others and not _readable(os.path.join(folder, n))]
    if stray:
        raise ScanError(
            folder,
            f"{len(stray)} DICOM file(s) could not be read ({', '.join(stray[:3])}"
            f"{', ...' if len(stray) > 3 else ''}): damaged or truncated; "
            f"{_named(series_id)} would have a hole. Remove or replace them",
        )


def _check_spacing(folder: str, series_id: str, positions: list) -> None:
    """ScanError when sorted (position along the slice normal, file name) pairs repeat a position or
    leave a gap (slices missing)."""
    steps = np.diff([p for p, _ in positions])
    same = [(a[1], b[1]) for a, b, d in zip(positions, positions[1:], steps) if d < 1e-3]
    if same:
        raise ScanError(
            folder,
            f"{len(same)} slice(s) of {_named(series_id)} share a position with another "
            f"({same[0][0]} and {same[0][1]}): duplicated files, or a series without "
            "slice positions; a volume needs one slice per position",
        )
    if steps.size >= 2:
        typical = float(np.median(steps))
        gaps = [
            (positions[i][1], positions[i + 1][1], float(d))
            for i, d in enumerate(steps)
            if abs(d - typical) > 0.1 * typical + 1e-3
        ]
        if gaps:
            a, b, d = gaps[0]
            raise ScanError(
                folder,
                f"{_named(series_id)} is not evenly spaced: {d:.3g} mm between {a} and {b} "
                f"where the slices are {typical:.3g} mm apart ({len(gaps)} such gap(s)): "
                "slices are missing",
            )


def read_folder(folder: str, series_id: str) -> tuple:
    """(image, series_id, modality) of one series of a DICOM folder (the largest unless named)."""
    sitk = _sitk()
    series = list_series(folder)
    if not series:
        raise ScanError(folder, "no DICOM series found in this folder (it holds no readable DICOM files)")
    if series_id:
        if series_id not in [s[0] for s in series]:
            raise ScanError(
                folder,
                f"DICOM series {series_id!r} is not in this folder; it holds: "
                + ", ".join(f"{s[0]} ({s[1]} files)" for s in series),
            )
    else:
        series_id = series[0][0]
    files = sitk.ImageSeriesReader.GetGDCMSeriesFileNames(folder, series_id)
    if len(files) < 2:
        raise ScanError(folder, f"DICOM series {series_id!r} has only {len(files)} slice; a 3D volume needs at least 2")
    modality = check_slices(folder, series_id, files)
    return files, series_id, modality


def read_files(folder: str, series_id: str, files: list) -> Any:
    reader = _sitk().ImageSeriesReader()
    reader.SetFileNames(files)
    try:
        return reader.Execute()
    except RuntimeError as exc:
        raise ScanError(folder, f"DICOM series {series_id!r} could not be read: {itk_message(exc)}") from None
