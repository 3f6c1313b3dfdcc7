# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing files so that a reader never sees half of one and no user's file is overwritten by a
temporary: write to a uniquely named temporary beside the target, rename it when complete.

Every file the add-on writes is made here, with the mode any program's new file gets (0666 less the
user's umask: 0644 under umask 022), so that colleagues and cluster workers can read the figures.
``tempfile.mkstemp`` is not used for that reason: its files are 0600 whatever the umask, and the
rename keeps that mode."""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager

from .errors import OutputError

PREFIX = ".npr-anatomy-"


def new_file_beside(path: str, suffix: str = "", prefix: str = PREFIX) -> str:
    """Create an empty, uniquely named file in ``path``'s folder (created exclusively, mode 0666 less
    the umask, as the kernel applies it: no race with other threads reading the umask); its path."""
    folder = os.path.dirname(os.path.abspath(path))
    for _ in range(100):
        tmp = os.path.join(folder, f"{prefix}{secrets.token_hex(6)}{suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"{folder}: no free temporary name after 100 tries")


@contextmanager
def replaced_atomically(path: str, suffix: str = "") -> Iterator[str]:
    """Yield a temporary path in ``path``'s folder to write; on success it replaces ``path``, on any
    failure it is removed (the target stays as it was)."""
    tmp = new_file_beside(path, suffix)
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
        raise OutputError(
            f"{path}: is an existing folder; name the image file to write (e.g. {path.rstrip('/')}/figure.png)"
        )
    folder = os.path.dirname(os.path.abspath(path)) or "."
    probe = folder
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise OutputError(f"cannot write {path}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK):
        raise OutputError(f"cannot write {path}: folder {probe} is not writable")
    return path
