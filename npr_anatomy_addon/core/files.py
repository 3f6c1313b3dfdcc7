# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing files so that a reader never sees half of one and no user's file is overwritten by a
temporary: write to a uniquely named temporary beside the target, rename it when complete."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager

from .errors import OutputError


@contextmanager
def replaced_atomically(path: str, suffix: str = "") -> Iterator[str]:
    """Yield a temporary path in ``path``'s folder to write; on success it replaces ``path``, on any
    failure it is removed (the target stays as it was)."""
    fd, tmp = tempfile.mkstemp(prefix=".npr-anatomy-", suffix=suffix, dir=os.path.dirname(os.path.abspath(path)))
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def check_writable(path: str) -> str:
    """Fail early, before any work, when ``path`` cannot be written: OutputError naming the path or
    the nearest existing folder (folders that do not exist yet are created later)."""
    if os.path.isdir(path):
        raise OutputError(f"{path}: is an existing folder; name the image file to write (e.g. {path.rstrip('/')}"
                          "/figure.png)")
    folder = os.path.dirname(os.path.abspath(path)) or "."
    probe = folder
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise OutputError(f"cannot write {path}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK):
        raise OutputError(f"cannot write {path}: folder {probe} is not writable")
    return path
