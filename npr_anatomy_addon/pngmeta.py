# SPDX-License-Identifier: GPL-3.0-or-later
"""Text metadata in PNG files (iTXt chunks), with the standard library only (Blender has no Pillow,
and its own stamp "Note" is cut at 768 characters)."""

from __future__ import annotations

import os
import struct
import zlib

SIGNATURE = b"\x89PNG\r\n\x1a\n"
CONFIG_KEY = "npr_anatomy_config"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def add_text(path, key: str, text: str):
    """Insert a compressed iTXt chunk ``key`` = ``text`` before IEND (file replaced atomically)."""
    path = os.fspath(path)
    with open(path, "rb") as fh:
        data = fh.read()
    if not data.startswith(SIGNATURE) or data[-12:-8] != b"\x00\x00\x00\x00" or data[-8:-4] != b"IEND":
        raise ValueError(f"{path}: not a PNG file ending in IEND")
    payload = key.encode("latin-1") + b"\x00" + b"\x01\x00" + b"\x00" + b"\x00" + zlib.compress(text.encode("utf-8"))
    tmp = path + ".tmp"
    with open(tmp, "wb") as fh:
        fh.write(data[:-12] + _chunk(b"iTXt", payload) + data[-12:])
    os.replace(tmp, path)


def read_text(path) -> dict:
    """All tEXt/iTXt chunks of a PNG as {key: text}."""
    with open(os.fspath(path), "rb") as fh:
        data = fh.read()
    out, pos = {}, len(SIGNATURE)
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        if kind == b"tEXt":
            k, _, v = body.partition(b"\x00")
            out[k.decode("latin-1")] = v.decode("latin-1")
        elif kind == b"iTXt":
            k, _, rest = body.partition(b"\x00")
            compressed, rest = rest[0], rest[2:]
            _lang, _, rest = rest.partition(b"\x00")
            _tkey, _, text = rest.partition(b"\x00")
            out[k.decode("latin-1")] = (zlib.decompress(text) if compressed else text).decode("utf-8")
        pos += 12 + length
    return out
