# SPDX-License-Identifier: GPL-3.0-or-later
"""Errors the add-on reports to the user.

Every failure that comes from the user's input is a :class:`ScanError`: it names the file and the
problem in one sentence that can go straight into Blender's report or onto stderr.
"""

from __future__ import annotations

import os

from .siblings import schema

NprAnatomyError = schema.NprAnatomyError    # the base, declared in the lowest layer (the schema)
LookError = schema.LookError                # a bad key or value in a look, config or panel


class ScanError(NprAnatomyError):
    """A scan could not be read or turned into a volume."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = os.fspath(path) if path is not None else None
        self.problem = problem
        where = f"{self.path}: " if self.path else ""
        super().__init__(f"{where}{problem}")


class CacheError(NprAnatomyError):
    """The cache folder cannot be used (missing, unwritable, full)."""


class Cancelled(NprAnatomyError):
    """The user cancelled a long-running job."""

    def __init__(self, message: str = "cancelled by the user") -> None:
        super().__init__(message)
