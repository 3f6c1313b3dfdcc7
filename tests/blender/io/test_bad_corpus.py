# SPDX-License-Identifier: GPL-3.0-or-later
"""The generated bad-input corpus (``bad_corpus.py``, 100 cases) through the command line and the
import operator: one clear line naming the file and the problem, exit status 1, no traceback, no
hang, nothing accepted as garbage, no file changed or left behind, the scene as it was."""

from __future__ import annotations

import os

import bpy
import pytest
from support.bad_corpus import CASES
from support.paths import tree_digest
from support.scene import scene_counts

from npr_anatomy_addon.__main__ import main

SCAN_CASES = [c for c in CASES if c.kind == "scan"]


def _named(case, args) -> str:
    return os.path.basename(args[0].rstrip("/"))


def _run_cli(case, tmp_path, capsys):
    src = tmp_path / "in"
    src.mkdir()
    args = case.build(src)
    cache = tmp_path / "cache"
    before = tree_digest(src)
    command = "import" if case.kind == "scan" else "render"
    rc = main([command, *args, "--cache-dir", str(cache)])
    err = capsys.readouterr().err
    return rc, err, args, src, cache, before


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_command_line(case, tmp_path, capsys, fresh):
    rc, err, args, src, cache, before = _run_cli(case, tmp_path, capsys)
    assert "Traceback" not in err, err
    if case.words is None:  # input that must be read, not refused
        assert rc == 0, err
        warned = [ln for ln in err.splitlines() if ln.startswith("warning:")]
        if case.warns:
            assert len(warned) == 1 and all(w in warned[0] for w in case.warns), err
            assert _named(case, args) in warned[0] or case.kind != "scan", warned
        return
    lines = [ln for ln in err.splitlines() if ln.startswith("npr_anatomy: error:")]
    assert rc == 1 and len(lines) == 1, err
    msg = lines[0]
    for word in case.words:
        assert word in msg, msg
    if case.expect_name:
        assert _named(case, args) in msg, msg
    assert "unexpected error" not in msg, msg
    if os.path.isdir(src):
        assert tree_digest(src) == before, "the user's files are unchanged"
        leftovers = [n for n in os.listdir(src) if n.startswith((".npr-anatomy-", ".tmp-"))]
        assert not leftovers and not os.path.isfile(src / "out.png"), leftovers
    if case.kind == "scan":
        assert not cache.exists(), "a failed import leaves no cache folder behind"


def test_corpus_is_large_enough():
    assert len(CASES) >= 60 and len({c.name for c in CASES}) == len(CASES)


@pytest.mark.parametrize(
    "case",
    [c for c in SCAN_CASES if c.words and c.name != "mha_memory_limit"],
    ids=[c.name for c in SCAN_CASES if c.words and c.name != "mha_memory_limit"],
)
def test_import_operator(case, tmp_path, addon, capfd, monkeypatch):
    from npr_anatomy_addon.ui import prefs

    cache = tmp_path / "cache"
    monkeypatch.setattr(prefs, "cache_dir_for", lambda context=None: str(cache))
    src = tmp_path / "in"
    src.mkdir()
    args = case.build(src)
    before_files, before_scene = tree_digest(src), scene_counts()
    with pytest.raises(RuntimeError) as info:
        bpy.ops.npr_anatomy.import_scan(filepath=args[0])
    msg = str(info.value)
    for word in case.words:
        assert word in msg, msg
    assert scene_counts() == before_scene and bpy.context.scene.camera is None
    assert tree_digest(src) == before_files and not cache.exists()
    assert "Traceback" not in capfd.readouterr().err


def test_operator_memory_limit_is_a_preference(tmp_path, addon, monkeypatch):
    from support.bad_corpus import volume

    from npr_anatomy_addon.ui import prefs

    path = tmp_path / "scan.mha"
    import SimpleITK as sitk

    sitk.WriteImage(volume(), str(path))
    monkeypatch.setattr(prefs, "cache_dir_for", lambda context=None: str(tmp_path / "cache"))
    monkeypatch.setattr(prefs, "memory_limit", lambda context=None: 1e5)
    with pytest.raises(RuntimeError, match="too large.*Memory limit"):
        bpy.ops.npr_anatomy.import_scan(filepath=str(path))
    monkeypatch.setattr(prefs, "memory_limit", lambda context=None: 0.0)
    assert bpy.ops.npr_anatomy.import_scan(filepath=str(path)) == {"FINISHED"}


LOOK_CASES = [
    c
    for c in CASES
    if c.kind == "render"
    and c.name.startswith(("config_", "look_"))
    and c.name != "config_missing_light"
    and c.words is not None
]


@pytest.mark.parametrize("case", LOOK_CASES, ids=[c.name for c in LOOK_CASES])
def test_load_look_operator(case, tmp_path, addon, capfd, monkeypatch):
    """The bad looks through the panel's Load Look: refused in words, the scan's look unchanged."""
    from support import layout_check

    from npr_anatomy_addon.ui import panels, prefs, props

    monkeypatch.setattr(prefs, "cache_dir_for", lambda context=None: str(tmp_path / "cache"))
    src = tmp_path / "in"
    src.mkdir()
    args = case.build(src)
    assert bpy.ops.npr_anatomy.import_scan(filepath=args[2]) == {"FINISHED"}
    obj = bpy.context.active_object
    before_look, before_files = props.read_look(obj).to_dict(), tree_digest(src)
    with pytest.raises(RuntimeError) as info:
        bpy.ops.npr_anatomy.load_look(filepath=args[0])
    for word in case.words:
        assert word in str(info.value), str(info.value)
    assert props.read_look(obj).to_dict() == before_look and tree_digest(src) == before_files
    assert "Traceback" not in capfd.readouterr().err
    texts = layout_check.draw(panels.NPR_ANATOMY_PT_main, bpy.context).texts()
    assert any("outside its folder" in t for t in texts) == case.name.startswith("look_image_outside")
