# SPDX-License-Identifier: GPL-3.0-or-later
"""The pixel data of a scan file holds what its header promises (a ``headers.Layout``): the sizes checked
before ITK opens the file, the data itself while ITK decodes it (``scan_files`` runs the check on a thread
beside ITK's reading; its error is the one reported): the byte count of raw data; for compressed data the
whole stream, decoded in chunks and thrown away (zlib/gzip/bzip2 from the standard library check their own
checksums and ends); the count of text values. Nothing here allocates the volume.

Written by hand because no library the add-on ships does it: SimpleITK reports these problems as
console warnings, not errors, and offers no way to check a stream without decoding into the image.
"""

from __future__ import annotations

import bz2
import os
import stat
import zlib
from pathlib import Path
from typing import Any, BinaryIO

from ..core.errors import ScanError
from .headers import Layout

_CHUNK = 1 << 20  # bytes read per step while checking a stream
_OUT_STEP = 1 << 24  # most bytes decoded per step (a small bomb cannot expand at once)
_DEFLATE_RATIO = 1032  # the most a deflate stream (zlib, gzip) expands: 258 bytes per 2 bits


def _data_size(layout: Layout) -> int:
    """The size of the file holding the pixels; ScanError when it is missing or not a file."""
    data = layout.data
    assert data is not None, "only a layout with a data file of its own is sized"
    try:
        st = os.stat(data)
    except FileNotFoundError:
        raise ScanError(layout.header, f"its data file {data.name} is missing (looked in {data.parent})") from None
    except OSError as exc:
        raise ScanError(data, f"its data file cannot be opened ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise ScanError(layout.header, f"its data file {data} is not a file (a folder, pipe or device)")
    return st.st_size


def check_sizes(layout: Layout) -> None:
    """Before the memory check (a header that lies about gigabytes over a small file is a short file, not a
    large scan): ScanError when the data file cannot hold what the header promises, by its size alone."""
    if layout.data is None:
        return
    size, need = _data_size(layout), layout.nbytes
    where = layout.header if layout.data == layout.header else layout.data
    have = size - max(0, layout.offset) if layout.offset >= 0 else size
    if layout.encoding == "raw" and have < need:
        raise ScanError(
            where,
            f"is too short for its header (truncated): it holds {max(0, have)} bytes of pixel data "
            f"but the header {layout.header.name} ({layout.what}) needs {need}",
        )
    if layout.encoding in ("zlib", "gzip") and size * _DEFLATE_RATIO < need:
        raise ScanError(
            where,
            f"is too short for its header: {size} bytes of {layout.encoding} data cannot decode to "
            f"the {need} bytes the header {layout.header.name} ({layout.what}) needs",
        )


def check_data(layout: Layout) -> list:
    """ScanError when the pixel data is missing, short, or a damaged stream; the warnings (data the header
    does not account for, and ``layout.warnings``)."""
    data = layout.data
    if data is None:
        return list(layout.warnings)
    where = layout.header if data == layout.header else data
    check_sizes(layout)
    need = layout.nbytes
    if layout.encoding == "raw":
        have = _data_size(layout) - max(0, layout.offset)
        if layout.offset >= 0 and have > need:
            return layout.warnings + [
                f"{where.name}: holds {have} bytes of pixel data, more than the {need} the header "
                f"{layout.header.name} ({layout.what}) needs: the first {need} were read (is the header's size or "
                "type right?)"
            ]
        return list(layout.warnings)
    # a .nii.gz compresses its header too: the pixels start at vox_offset inside the stream
    in_stream = layout.format == "NIfTI"
    with open(data, "rb") as fh:
        fh.seek(0 if in_stream else max(0, layout.offset))
        if layout.encoding in ("ascii", "hex"):
            have = _text_values(fh, layout.encoding)
            need = layout.voxels * (1 if layout.encoding == "ascii" else layout.value_bytes * 2)
            unit = "values" if layout.encoding == "ascii" else "hex digits"
        else:
            skip = layout.offset if in_stream else 0
            have = _decoded_size(fh, layout.encoding, need + skip, where) - skip
            unit = "bytes"
    if have < need:
        raise ScanError(
            where,
            f"is damaged: its {layout.encoding} pixel data decodes to {max(0, have)} {unit} but "
            f"the header ({layout.what}) needs {need}",
        )
    return list(layout.warnings)


def check_stream(path: Path, encoding: str) -> int:
    """ScanError when the whole compressed file ``path`` is not a complete, intact stream; its decoded size."""
    with open(path, "rb") as fh:
        return _decoded_size(fh, encoding, 1 << 62, path)


def _decoded_size(fh: BinaryIO, encoding: str, need: int, where: Path) -> int:
    """Bytes the compressed stream from ``fh`` decodes to (decoded in steps and dropped). The whole
    stream is read, so its checksum is checked, unless it holds far more than ``need``."""

    def fresh() -> Any:
        if encoding == "bzip2":
            return bz2.BZ2Decompressor()
        return zlib.decompressobj(31 if encoding == "gzip" else 47)  # 47: zlib or gzip header

    dec, total, pending = fresh(), 0, b""
    try:
        while True:
            chunk = pending or fh.read(_CHUNK)
            pending = b""
            if not chunk:
                break
            while chunk:
                if encoding == "bzip2":
                    out, chunk = dec.decompress(chunk, _OUT_STEP), b""
                    while not dec.eof and not dec.needs_input:
                        total += len(out)
                        out = dec.decompress(b"", _OUT_STEP)
                else:
                    out = dec.decompress(chunk, _OUT_STEP)
                    chunk = dec.unconsumed_tail
                total += len(out)
                if dec.eof:
                    rest = dec.unused_data
                    if encoding == "gzip" and rest.startswith(b"\x1f\x8b"):  # another gzip member
                        dec, chunk = fresh(), rest
                        continue
                    return total
                if total > need + (16 << 20):
                    return total  # far more than the header needs: ITK reads the first part
        if not dec.eof:
            raise ScanError(
                where,
                f"is damaged: its {encoding} pixel data ends early (the stream stops after "
                f"{total} of the {need} bytes the header needs)",
            )
    except (zlib.error, OSError, EOFError, ValueError) as exc:
        raise ScanError(where, f"is damaged: its {encoding} pixel data cannot be decoded ({exc})") from None
    return total


def _text_values(fh: BinaryIO, encoding: str) -> int:
    count, tail = 0, b""
    while True:
        chunk = fh.read(_CHUNK)
        if not chunk:
            break
        text = tail + chunk
        if encoding == "ascii":
            parts = text.split()
            tail = parts.pop() if parts and not text[-1:].isspace() else b""
            count += len(parts)
        else:
            count += sum(1 for b in text if chr(b) in "0123456789abcdefABCDEF")
    return count + (1 if tail else 0)
