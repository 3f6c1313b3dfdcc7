# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared fixtures: real Blender (the bpy module), a fresh empty file per test, real scans.

The tests mirror the package: ``fast/<stage>/`` needs no Blender (``make test-fast`` runs it alone,
with ``bpy`` made unimportable), ``blender/<stage>/`` runs under the ``bpy`` module; what they share
lies in ``support/`` (paths and scans, the bad-input corpus, the phantom, the layout checker).
"""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest

# Keep every cache the tests make out of the user's folders: the add-on's default cache and Mesa's
# shader cache (software GL compiles EEVEE's shaders once per cache) in a temporary folder. Under
# pytest-xdist the workers inherit the controller's folder: each worker gets its own cache home in it
# (a test that imports into the default cache sees only its own process's entries), and all share one
# Mesa shader cache (Mesa's disk cache is safe for concurrent processes), so a shader compiled by
# one worker, or by a Blender subprocess, is not compiled again by the other.
_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
_RUN_CACHE = os.environ.get("NPR_ANATOMY_TEST_CACHE") if _WORKER else None
if not _RUN_CACHE or not os.path.isdir(_RUN_CACHE):
    _RUN_CACHE = tempfile.mkdtemp(prefix="npr-anatomy-test-cache-")
    os.environ["NPR_ANATOMY_TEST_CACHE"] = _RUN_CACHE
_CACHE_HOME = os.path.join(_RUN_CACHE, _WORKER) if _WORKER else _RUN_CACHE
os.makedirs(_CACHE_HOME, exist_ok=True)
os.environ["XDG_CACHE_HOME"] = _CACHE_HOME
os.environ["MESA_SHADER_CACHE_DIR"] = _RUN_CACHE  # Mesa adds its mesa_shader_cache/

import bpy  # noqa: E402
from support.paths import HEAD_SMALL  # noqa: E402

import npr_anatomy_addon  # noqa: E402


@pytest.fixture
def fresh():
    """A fresh, empty Blender file."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    yield bpy.context
    bpy.ops.wm.read_factory_settings(use_empty=True)


@pytest.fixture
def addon(fresh):
    """The add-on registered (as the extension would), unregistered afterwards."""
    npr_anatomy_addon.register()
    yield npr_anatomy_addon
    npr_anatomy_addon.unregister()


@pytest.fixture
def panel_scan(addon, cache_dir, monkeypatch):
    """The small CT head imported through the panel's import operator (panel properties set)."""
    monkeypatch.setattr("npr_anatomy_addon.ui.prefs.cache_dir_for", lambda context: cache_dir)
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL, orientation="LPI") == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.npr_anatomy.initialized
    return obj


@pytest.fixture
def cache_dir(tmp_path):
    d = tmp_path / "cache"
    d.mkdir()
    return str(d)


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_CACHE_HOME, ignore_errors=True)  # a worker's own; the controller's (or a serial run's): all
