# SPDX-License-Identifier: GPL-3.0-or-later
"""Where things are: the repository, the bundled samples, the project's shared scans, the tests' data. Pure."""

from __future__ import annotations

import hashlib
import os
import shutil
import stat

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TEST_DATA = os.path.join(ROOT, "tests", "data")
GOLDEN_DIR = os.path.join(ROOT, "tests", "golden")
SAMPLES = os.path.join(ROOT, "npr_anatomy_addon", "data", "samples")
# The project's shared scans (../shared/data beside the checkout); tests that need them skip without.
SHARED_DATA = os.environ.get("NPR_ANATOMY_DATA") or os.path.join(os.path.dirname(ROOT), "shared", "data")

HEAD_SMALL = os.path.join(SAMPLES, "ct_head_small", "headsq.mhd")
HEAD = os.path.join(SAMPLES, "ct_head", "CThead.mha")


def shared(*parts):
    path = os.path.join(SHARED_DATA, *parts)
    if not os.path.exists(path):
        pytest.skip(f"shared scan not available: {path}", allow_module_level=True)  # also at import
    return path


def inkscape_env(folder) -> dict:
    """The environment for an Inkscape a test runs: its profile (preferences, which it rewrites on exit)
    in ``folder``, neither the user's ``~/.config/inkscape`` nor one that tests in parallel processes share."""
    return {**os.environ, "INKSCAPE_PROFILE_DIR": os.path.join(os.fspath(folder), "inkscape-profile")}


def tree_digest(folder) -> dict:
    """Name -> (size, mtime, sha1) of every file under ``folder``: proves nothing was modified."""
    out = {}
    for dirpath, _, names in os.walk(folder):
        for n in names:
            p = os.path.join(dirpath, n)
            st = os.lstat(p)
            if not stat.S_ISREG(st.st_mode):  # links, pipes: their kind and target, never opened
                out[os.path.relpath(p, folder)] = (stat.S_IFMT(st.st_mode), os.readlink(p) if os.path.islink(p) else "")
                continue
            with open(p, "rb") as fh:
                out[os.path.relpath(p, folder)] = (st.st_size, st.st_mtime_ns, hashlib.sha1(fh.read()).hexdigest())
    return out


def copy_sample(tmp_path, name="ct_head_small"):
    dst = tmp_path / name
    shutil.copytree(os.path.join(SAMPLES, name), dst)
    for p in dst.iterdir():
        os.chmod(p, 0o644)
    return dst
