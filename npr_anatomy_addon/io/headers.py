# SPDX-License-Identifier: GPL-3.0-or-later
"""What a scan file's header promises, checked before ITK decodes a byte.

ITK trusts headers: it fills missing or undecodable pixel data with zeros (a warning on the console at
best), silently takes the absolute value of a negative spacing, turns a non-numeric or NaN spacing into
0, and clamps a size that overflows. So before reading, this module parses the header of each format
itself (MetaImage and NRRD are short text headers; NIfTI's binary header is read through ITK's own
metadata), checks every number it needs, and then checks that the pixel data really holds what the
header promises (``pixel_data``): the byte count of raw data, and for compressed data the whole
stream, decoded in chunks and thrown away. Nothing here allocates the volume.

Written by hand because no library the add-on ships does it: SimpleITK reports these problems as
console warnings, not errors, and offers no way to check a stream without decoding into the image.
"""

from __future__ import annotations

import gzip
import math
import re
import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from ..core.errors import ScanError

# Bytes per value of each header's type names.
MET_TYPES = {
    "MET_CHAR": 1,
    "MET_UCHAR": 1,
    "MET_SHORT": 2,
    "MET_USHORT": 2,
    "MET_INT": 4,
    "MET_UINT": 4,
    "MET_LONG": 4,
    "MET_ULONG": 4,
    "MET_LONG_LONG": 8,
    "MET_ULONG_LONG": 8,
    "MET_FLOAT": 4,
    "MET_DOUBLE": 8,
}
NRRD_TYPES = {
    "signed char": 1,
    "int8": 1,
    "int8_t": 1,
    "uchar": 1,
    "unsigned char": 1,
    "uint8": 1,
    "uint8_t": 1,
    "short": 2,
    "short int": 2,
    "signed short": 2,
    "signed short int": 2,
    "int16": 2,
    "int16_t": 2,
    "ushort": 2,
    "unsigned short": 2,
    "unsigned short int": 2,
    "uint16": 2,
    "uint16_t": 2,
    "int": 4,
    "signed int": 4,
    "int32": 4,
    "int32_t": 4,
    "uint": 4,
    "unsigned int": 4,
    "uint32": 4,
    "uint32_t": 4,
    "longlong": 8,
    "long long": 8,
    "int64": 8,
    "int64_t": 8,
    "ulonglong": 8,
    "unsigned long long": 8,
    "uint64": 8,
    "uint64_t": 8,
    "float": 4,
    "double": 8,
}
_NRRD_ENCODINGS = {
    "raw": "raw",
    "gzip": "gzip",
    "gz": "gzip",
    "bzip2": "bzip2",
    "bz2": "bzip2",
    "ascii": "ascii",
    "txt": "ascii",
    "text": "ascii",
    "hex": "hex",
}
HEADER_LIMIT = 1 << 20  # a text header longer than this is not a header


@dataclass
class Layout:
    """Where a file's pixel data is and what it must decode to."""

    format: str  # "MetaImage", "NRRD", "NIfTI"
    header: Path  # the file the user named
    size: tuple  # voxels per axis, as the header says (Python ints: no overflow)
    value_bytes: int  # bytes per voxel (all components)
    data: Path | None = None  # the file holding the pixels (None: not checked, e.g. slice lists)
    offset: int = 0  # where the pixels start in ``data`` (-1: at its end, MetaImage HeaderSize -1)
    encoding: str = "raw"  # raw, zlib, gzip, bzip2, ascii, hex
    what: str = ""  # the header's words for size and type, for messages
    warnings: list = field(default_factory=list)  # what the header says that was read with an assumption

    @property
    def voxels(self) -> int:
        return math.prod(self.size)

    @property
    def nbytes(self) -> int:
        return self.voxels * self.value_bytes


def itk() -> ModuleType:
    """SimpleITK, with its console warnings off: every problem they describe (non-uniform DICOM
    sampling, data not read completely...) is checked here and reported as an error in words."""
    import SimpleITK as sitk  # imported lazily: the add-on registers before the wheel is needed

    sitk.ProcessObject.SetGlobalWarningDisplay(False)
    return sitk


def itk_message(exc: Exception) -> str:
    """ITK's reason from one of its exceptions, without the source-file noise: the ``ITK ERROR``
    sentence and the lines under it (NRRD's ``[nrrd]`` chain: its innermost reason)."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    keep = []
    for ln in lines:
        if ln.startswith("Exception thrown") or re.search(r"\.(cxx|hxx|h):\d+:?$", ln):
            continue
        ln = re.sub(r"^(?:ITK ERROR|itk::ERROR|sitk::ERROR|Description):\s*(?:\w+\(0x[0-9a-f]+\):\s*)?", "", ln)
        ln = re.sub(r"^\[nrrd\]\s*\w+:\s*", "", ln)
        if re.match(r"^\w+: Error reading .*:$", ln):  # "ReadImageInformation: Error reading x.nrrd:"
            continue
        if ln and ln not in keep and not ln.startswith("trouble"):
            keep.append(ln)
    if len(keep) > 2:
        keep = [keep[0], keep[-1]]
    msg = "; ".join(keep) or repr(exc)
    return msg[:400]


def _error(path: Path, problem: str) -> ScanError:
    return ScanError(path, problem)


def _read_header(path: Path, what: str) -> bytes:
    with open(path, "rb") as fh:
        head = fh.read(HEADER_LIMIT)
    if b"\0" in head[:64] and what != "NIfTI":
        raise _error(path, f"is not a valid {what} file: it starts with binary data, not a text header")
    return head


def _numbers(path: Path, fmt: str, key: str, text: str, count: int | None, kind: type = float) -> list:
    """The numbers of one header field; ScanError naming the field when one is not a number."""
    parts = text.replace(",", " ").replace("(", " ").replace(")", " ").split()
    try:
        values = [kind(p) for p in parts]
    except ValueError:
        raise _error(
            path,
            f"is not a valid {fmt} header: {key} {text.strip()!r} is not a list of "
            f"{'whole numbers' if kind is int else 'numbers'}",
        ) from None
    if count is not None and len(values) != count:
        raise _error(path, f"is not a valid {fmt} header: {key} has {len(values)} values, {count} expected")
    if kind is float and not all(math.isfinite(v) for v in values):
        raise _error(
            path, f"is not a valid {fmt} header: {key} {text.strip()!r} holds a value that is not a finite number"
        )
    return values


def check_spacing(path: Path, spacing: Sequence[float], fmt: str) -> None:
    """Spacing must be positive and plausible: from 0.1 micrometre (micro-CT) to 1 metre per voxel."""
    for axis, s in zip("xyz", spacing):
        if not math.isfinite(s) or s == 0:
            where = f" in its {fmt} header" if fmt else ""
            raise _error(path, f"has no usable voxel spacing along {axis} ({s!r} mm{where})")
        if s < 0:
            raise _error(
                path,
                f"has a negative voxel spacing along {axis} ({s:g} mm); a mirrored axis belongs "
                "in the direction matrix, not the spacing: fix the header",
            )
        if s < 1e-4 or s > 1000.0:
            raise _error(
                path,
                f"has an implausible voxel spacing along {axis} ({s:g} mm; expected 0.0001 to "
                "1000 mm): the header is damaged or in other units",
            )


def _fields(text: str, sep: str) -> dict:
    out: dict = {}
    for line in text.splitlines():
        if sep in line and not line.lstrip().startswith("#"):
            key, value = line.split(sep, 1)
            out.setdefault(key.strip().lower(), value.strip().lstrip("=").strip())
    return out


def _decode(raw: bytes) -> str:
    # Header text is bytes: decoded as UTF-8 with surrogates, a data file name in any encoding maps
    # back to the same bytes on disk (os.fsencode), where latin-1 would misread a UTF-8 name.
    return raw.decode("utf-8", errors="surrogateescape")


def metaimage(path: Path) -> Layout:
    head = _read_header(path, "MetaImage")
    text, offset, pos = "", -1, 0
    for line in head.splitlines(keepends=True):  # the header ends at the ElementDataFile line
        pos += len(line)
        text += _decode(line)
        if line.split(b"=", 1)[0].strip().lower() == b"elementdatafile":
            offset = pos
            break
    fields = _fields(text, "=")
    if "ndims" not in fields or "dimsize" not in fields or "elementdatafile" not in fields:
        missing = [k for k in ("NDims", "DimSize", "ElementDataFile") if k.lower() not in fields]
        raise _error(path, f"is not a valid MetaImage header: no {', '.join(missing)}")
    ndims = _numbers(path, "MetaImage", "NDims", fields["ndims"], 1, int)[0]
    size = _numbers(path, "MetaImage", "DimSize", fields["dimsize"], ndims, int)
    if min(size) < 1:
        raise _error(path, f"is not a valid MetaImage header: DimSize {fields['dimsize']!r} has a size below 1")
    for key in ("ElementSpacing", "ElementSize"):
        if key.lower() in fields:
            check_spacing(path, _numbers(path, "MetaImage", key, fields[key.lower()], ndims), "MetaImage")
            break
    for key in ("Offset", "Position", "Origin", "TransformMatrix", "Rotation", "Orientation"):
        if key.lower() in fields:
            _numbers(path, "MetaImage", key, fields[key.lower()], None)
    etype = fields.get("elementtype", "").upper()
    if etype not in MET_TYPES:
        raise _error(
            path,
            f"is not a valid MetaImage header: ElementType {fields.get('elementtype', '')!r} is not "
            "one of " + ", ".join(MET_TYPES),
        )
    channels = _numbers(
        path, "MetaImage", "ElementNumberOfChannels", fields.get("elementnumberofchannels", "1"), 1, int
    )[0]
    what = f"DimSize {'x'.join(map(str, size))}, {etype}"
    layout = Layout("MetaImage", path, tuple(size), MET_TYPES[etype] * max(1, channels), what=what)
    layout.encoding = "zlib" if fields.get("compresseddata", "false").lower() == "true" else "raw"
    datafile = fields["elementdatafile"]
    if datafile.upper() == "LOCAL":
        layout.data, layout.offset = path, offset
    elif datafile.upper().startswith("LIST"):
        _check_slice_list(path, head[offset:] if offset >= 0 else b"")
    elif "%" not in datafile:
        layout.data = path.parent / datafile
        header_size = _numbers(path, "MetaImage", "HeaderSize", fields.get("headersize", "0"), 1, int)[0]
        layout.offset = header_size if header_size >= 0 else -1
    return layout


def _check_slice_list(path: Path, rest: bytes) -> None:
    """``ElementDataFile = LIST``: the slice files named on the lines after it must exist (ITK's message
    for a missing one does not name it)."""
    for line in rest.splitlines():
        name = _decode(line).strip()
        if name and not (path.parent / name).is_file():
            raise _error(
                path,
                f"its slice file {name} (listed after ElementDataFile = LIST) is missing or not a "
                f"file (looked in {path.parent})",
            )


def nrrd(path: Path) -> Layout:
    head = _read_header(path, "NRRD")
    if not head.startswith(b"NRRD"):
        raise _error(path, "is not a valid NRRD file: it does not start with 'NRRD000x'")
    end = min((i for i in (head.find(b"\n\n"), head.find(b"\r\n\r\n")) if i >= 0), default=-1)
    detached_header = path.name.lower().endswith(".nhdr")
    if end < 0 and not detached_header:
        raise _error(path, "is not a valid NRRD file: its header never ends (no blank line before the data)")
    body = head if end < 0 else head[:end]
    offset = -1 if end < 0 else end + (4 if head[end : end + 4] == b"\r\n\r\n" else 2)
    fields = _fields(_decode(body), ":")
    if "sizes" not in fields or "type" not in fields:
        raise _error(
            path, "is not a valid NRRD header: no " + " or ".join(k for k in ("sizes", "type") if k not in fields)
        )
    size = _numbers(path, "NRRD", "sizes", fields["sizes"], None, int)
    if not size or min(size) < 1:
        raise _error(path, f"is not a valid NRRD header: sizes {fields['sizes']!r} has a size below 1")
    ntype = fields["type"].lower()
    if ntype not in NRRD_TYPES:
        raise _error(path, f"is not a valid NRRD header: type {fields['type']!r} is not a known NRRD type")
    if "spacings" in fields:
        values = [v for v in fields["spacings"].split() if v.lower() != "nan"]  # nan: an axis without spacing
        check_spacing(path, _numbers(path, "NRRD", "spacings", " ".join(values), None), "NRRD")
    if "space directions" in fields:
        vectors = [v for v in fields["space directions"].split() if v.lower() != "none"]
        _numbers(path, "NRRD", "space directions", " ".join(vectors), None)
    if "space origin" in fields:
        _numbers(path, "NRRD", "space origin", fields["space origin"], None)
    encoding = _NRRD_ENCODINGS.get(fields.get("encoding", "raw").lower())
    if encoding is None:
        raise _error(
            path,
            f"is not a valid NRRD header: encoding {fields.get('encoding')!r} is not one of "
            "raw, gzip, bzip2, ascii, hex",
        )
    layout = Layout(
        "NRRD",
        path,
        tuple(size),
        NRRD_TYPES[ntype],
        encoding=encoding,
        what=f"sizes {'x'.join(map(str, size))}, {ntype}",
    )
    datafile = fields.get("data file") or fields.get("datafile")
    skips = fields.get("line skip", "0") not in ("0", "") or fields.get("byte skip", "0") not in ("0", "")
    if datafile and not ("%" in datafile or datafile.upper().startswith("LIST") or skips):
        layout.data, layout.offset = path.parent / datafile, 0
    elif not datafile and not skips:
        layout.data, layout.offset = path, offset
    return layout


def nifti(path: Path, reader: Any) -> Layout:
    """A NIfTI file's layout from ITK's reading of its binary header (``reader`` has read the information)."""

    def meta(key: str, default: str = "0") -> str:
        return reader.GetMetaData(key) if reader.HasMetaDataKey(key) else default

    try:
        ndim = int(meta("dim[0]"))
        size = [int(meta(f"dim[{i}]", "1")) for i in range(1, max(1, min(ndim, 7)) + 1)]
        bitpix = int(meta("bitpix"))
        offset = int(float(meta("vox_offset", "352")))
    except ValueError:
        raise _error(path, "is not a valid NIfTI header (its dim, bitpix or vox_offset is not a number)") from None
    gz = path.name.lower().endswith(".gz")
    raw = _nifti1_pixdim(path, gz)
    if raw is not None and not all(math.isfinite(v) for v in raw[1:4]):
        # niftilib quietly turns a NaN/Inf pixdim into 1 mm: the raw header says what the file holds
        raise _error(path, f"has no usable voxel spacing: its NIfTI pixdim is {list(raw[1:4])!r}")
    spacing = [float(meta(f"pixdim[{i}]", "1")) for i in range(1, min(len(size), 3) + 1)]
    check_spacing(path, spacing, "NIfTI")
    layout = Layout(
        "NIfTI",
        path,
        tuple(size),
        max(1, bitpix // 8),
        data=path,
        offset=offset,
        encoding="gzip" if gz else "raw",
        what=f"dim {'x'.join(map(str, size))}, {bitpix}-bit",
    )
    zero = [axis for axis, v in zip("xyz", raw[1:4] if raw is not None else ()) if v == 0]
    if zero:  # niftilib quietly reads a zero pixdim as 1 mm
        used = [f"{s:g}" for axis, s in zip("xyz", reader.GetSpacing()) if axis in zero]
        layout.warnings.append(
            f"{path.name}: its NIfTI header gives the pixel size 0 along {', '.join(zero)} "
            f"(pixdim): read as {' x '.join(used)} mm there; if the voxels are not that size the "
            "anatomy is stretched: fix the header"
        )
    return layout


def _nifti1_pixdim(path: Path, gz: bool) -> tuple | None:
    """The raw pixdim[0..7] of a NIfTI-1 header (either byte order), None for NIfTI-2 or unreadable."""
    try:
        with gzip.open(path, "rb") if gz else open(path, "rb") as fh:
            head = fh.read(348)
    except (OSError, EOFError, zlib.error):
        return None
    for order in "<>":
        if len(head) == 348 and struct.unpack(order + "i", head[:4])[0] == 348:
            return struct.unpack(order + "8f", head[76:108])
    return None
