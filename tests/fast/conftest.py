# SPDX-License-Identifier: GPL-3.0-or-later
"""The fast tier: the pure modules (schema, style registry, looks, configs, transfer functions, the
TF plot), without Blender, in seconds: ``make test-fast``.

Run alone (``--confcutdir=tests/fast``, as ``make test-fast`` does), ``bpy`` is made unimportable
first, so a pure module that imports Blender fails here. Under the full suite Blender is already
loaded by ``tests/conftest.py`` and these tests simply run with the rest.
"""

from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
if "bpy" not in sys.modules:
    sys.modules["bpy"] = None  # import bpy -> ImportError
