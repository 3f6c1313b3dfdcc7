# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared fixtures: real Blender (the bpy module), a fresh empty file per test, real scans."""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
import sys
import tempfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SAMPLES = os.path.join(ROOT, "npr_anatomy_addon", "data", "samples")
# The project's shared scans (../shared/data beside the checkout); tests that need them skip without.
SHARED_DATA = os.environ.get("NPR_ANATOMY_DATA") or os.path.join(os.path.dirname(ROOT), "shared", "data")

# Keep every cache the tests make out of the user's folders.
_CACHE_HOME = tempfile.mkdtemp(prefix="npr-anatomy-test-cache-")
os.environ["XDG_CACHE_HOME"] = _CACHE_HOME

import bpy  # noqa: E402

HEAD_SMALL = os.path.join(SAMPLES, "ct_head_small", "headsq.mhd")
HEAD = os.path.join(SAMPLES, "ct_head", "CThead.mha")


def shared(*parts):
    path = os.path.join(SHARED_DATA, *parts)
    if not os.path.exists(path):
        pytest.skip(f"shared scan not available: {path}", allow_module_level=True)   # also at import
    return path


@pytest.fixture
def fresh():
    """A fresh, empty Blender file."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    yield bpy.context
    bpy.ops.wm.read_factory_settings(use_empty=True)


@pytest.fixture
def addon(fresh):
    """The add-on registered (as the extension would), unregistered afterwards."""
    import npr_anatomy_addon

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


def tree_digest(folder) -> dict:
    """Name -> (size, mtime, sha1) of every file under ``folder``: proves nothing was modified."""
    out = {}
    for dirpath, _, names in os.walk(folder):
        for n in names:
            p = os.path.join(dirpath, n)
            st = os.lstat(p)
            if not stat.S_ISREG(st.st_mode):   # links, pipes: their kind and target, never opened
                out[os.path.relpath(p, folder)] = (stat.S_IFMT(st.st_mode), os.readlink(p) if os.path.islink(p) else "")
                continue
            with open(p, "rb") as fh:
                out[os.path.relpath(p, folder)] = (st.st_size, st.st_mtime_ns, hashlib.sha1(fh.read()).hexdigest())
    return out


def scene_counts():
    return (len(bpy.data.objects), len(bpy.data.volumes), len(bpy.data.materials), len(bpy.data.cameras))


def copy_sample(tmp_path, name="ct_head_small"):
    dst = tmp_path / name
    shutil.copytree(os.path.join(SAMPLES, name), dst)
    for p in dst.iterdir():
        os.chmod(p, 0o644)
    return dst


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_CACHE_HOME, ignore_errors=True)


sys.path.insert(0, ROOT)


def no_post_effects(scene) -> bool:
    """The scene's compositor holds no image-space effect: no tree, or only the one that denoises the
    alpha when Cycles denoises (the same nodes as a tree built with no stack)."""
    import bpy

    from shader_nodes import post as post_nodes

    tree = scene.compositing_node_group
    if tree is None:
        return True
    ref = post_nodes.build_post_tree("NPR reference", None, "TRANSPARENT", {"BEAUTY": "ViewLayer"}, None, "FAST")
    try:
        return sorted(n.bl_idname for n in tree.nodes) == sorted(n.bl_idname for n in ref.nodes)
    finally:
        bpy.data.node_groups.remove(ref)
