# SPDX-License-Identifier: GPL-3.0-or-later
"""Errors the add-on reports to the user.

Every failure that comes from the user's input is a :class:`ScanError`: it names the file and the
problem in one sentence that can go straight into Blender's report or onto stderr.
"""

from __future__ import annotations

import os

from ..siblings import schema

NprAnatomyError = schema.NprAnatomyError  # the base, declared in the lowest layer (the schema)
LookError = schema.LookError  # a bad key or value in a look, config or panel


class ScanError(NprAnatomyError):
    """A scan could not be read or turned into a volume."""

    def __init__(self, path: str | os.PathLike[str] | None, problem: str) -> None:
        self.path = os.fspath(path) if path is not None else None
        self.problem = problem
        where = f"{self.path}: " if self.path else ""
        super().__init__(f"{where}{problem}")


class OutputError(NprAnatomyError):
    """An output path cannot be written (a folder, a read-only place)."""


class CacheError(NprAnatomyError):
    """The cache folder cannot be used (missing, unwritable, full)."""


class Cancelled(NprAnatomyError):
    """The user cancelled a long-running job."""

    def __init__(self, message: str = "cancelled by the user") -> None:
        super().__init__(message)


def describe(exc: BaseException, hint: str = "") -> str:
    """One line for any failure: the add-on's own errors as they are, the system's in words (the file
    and what went wrong), anything else as an unexpected error with ``hint`` (where the details are)."""
    if isinstance(exc, NprAnatomyError):
        return str(exc)
    if isinstance(exc, MemoryError):
        return (
            "out of memory: the scan or the image is too large for this machine; use a smaller image "
            "size, crop or downsample the scan, or close other programs"
        )
    if isinstance(exc, RecursionError):
        return "the input is nested too deeply to be read (thousands of levels): it is damaged or not meant for us"
    if isinstance(exc, OSError):
        what = exc.strerror or str(exc) or exc.__class__.__name__
        names = [os.fspath(n) for n in (exc.filename, exc.filename2) if n is not None]
        return f"{' -> '.join(map(str, names))}: {what.lower()}" if names else what
    text = f"unexpected error: {exc.__class__.__name__}: {exc}".rstrip(": ")
    return f"{text} ({hint})" if hint else text
