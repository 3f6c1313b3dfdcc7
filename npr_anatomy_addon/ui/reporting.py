# SPDX-License-Identifier: GPL-3.0-or-later
"""Every operator failure becomes one report: ``guard`` wraps an operator class's ``execute`` and
``invoke`` so an exception nobody expected is reported in words (``errors.describe``) and cancels the
operator, with the traceback in the system console only when Debug is on in the preferences."""

from __future__ import annotations

import functools
import traceback
from typing import Any, Callable

from ..core.errors import describe
from . import prefs

HINT = "turn on Debug in the add-on preferences for the details"


def _report(op: Any, context: Any, exc: Exception) -> set[str]:
    debug = prefs.debug(context)
    if debug:
        traceback.print_exc()
    op.report({"ERROR"}, describe(exc, hint="" if debug else HINT))
    return {"CANCELLED"}


def _guarded(method: Callable, name: str) -> Callable:
    # Blender checks the argument count of execute (self, context) and invoke (self, context, event)
    if name == "invoke":

        @functools.wraps(method)
        def run(self: Any, context: Any, event: Any) -> set[str]:
            try:
                return method(self, context, event)
            except Exception as exc:  # noqa: BLE001 - the one place an operator's failure becomes words
                return _report(self, context, exc)
    else:

        @functools.wraps(method)
        def run(self: Any, context: Any) -> set[str]:
            try:
                return method(self, context)
            except Exception as exc:  # noqa: BLE001
                return _report(self, context, exc)

    run.npr_guarded = True
    return run


def guard(cls: type) -> type:
    """``cls`` with its own ``execute``/``invoke`` guarded (once; inherited ones are guarded where defined)."""
    for name in ("execute", "invoke"):
        method = cls.__dict__.get(name)
        if method is None:
            for base in cls.__mro__[1:]:
                if name in base.__dict__:
                    method = base.__dict__[name]
                    break
        if (
            method is not None
            and not getattr(method, "npr_guarded", False)
            and getattr(method, "__module__", "").startswith(__package__.rpartition(".")[0])
        ):
            setattr(cls, name, _guarded(method, name))
    return cls
