# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input: a clear message naming the file and the problem; the scene and the user's files untouched."""

from __future__ import annotations

import bpy
import pytest
import SimpleITK as sitk
from support.look_files import xtoon_look
from support.paths import HEAD_SMALL, copy_sample, tree_digest
from support.scene import scene_counts

from npr_anatomy_addon.core.errors import CacheError
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.volume.pipeline import prepare_volume


def test_unwritable_cache_folder(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(CacheError) as info:
        prepare_volume(HEAD_SMALL, ImportSettings(), cache_dir=blocker / "cache")
    assert "not writable" in str(info.value) and str(blocker) in str(info.value)


@pytest.mark.parametrize("damage", ["truncate", "lie", "missing", "2d", "cache"])
def test_operator_reports_and_leaves_scene_and_files_alone(addon, tmp_path, damage, monkeypatch):
    src = copy_sample(tmp_path)
    target = src / "headsq.mhd"
    if damage == "truncate":
        with open(src / "headsq.raw", "r+b") as fh:
            fh.truncate(1000)
    elif damage == "lie":
        target.write_text(target.read_text().replace("MET_SHORT", "MET_DOUBLE"))
    elif damage == "missing":
        target = src / "gone.mhd"
    elif damage == "2d":
        target = src / "slice.mha"
        sitk.WriteImage(sitk.ReadImage(HEAD_SMALL)[:, :, 3], str(target))
    elif damage == "cache":
        blocker = tmp_path / "blocker"
        blocker.write_text("x")
        from npr_anatomy_addon.ui import prefs

        monkeypatch.setattr(prefs, "cache_dir_for", lambda context=None: str(blocker / "cache"))
    before_files = tree_digest(src)
    before_scene = scene_counts()
    with pytest.raises(RuntimeError) as info:
        bpy.ops.npr_anatomy.import_scan(filepath=str(target))
    msg = str(info.value)
    assert (target.name in msg) or ("blocker" in msg), msg
    assert scene_counts() == before_scene
    assert tree_digest(src) == before_files
    assert bpy.context.scene.camera is None


def test_debug_flag_shows_the_traceback_of_an_unexpected_failure(tmp_path, capsys, monkeypatch):
    from npr_anatomy_addon import __main__ as cli
    from npr_anatomy_addon.volume import pipeline

    def broken(*a, **kw):
        raise TypeError("a bug")

    monkeypatch.setattr(pipeline, "prepare_volume", broken)
    assert cli.main(["import", HEAD_SMALL, "--cache-dir", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [
        "npr_anatomy: error: unexpected error: TypeError: a bug (run again with --debug for the details)"
    ]
    assert cli.main(["import", HEAD_SMALL, "--cache-dir", str(tmp_path), "--debug"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().endswith("npr_anatomy: error: unexpected error: TypeError: a bug")


def test_an_operator_reports_an_unexpected_failure_in_words(addon, tmp_path, capfd, monkeypatch):
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.ui import prefs

    def broken(*a, **kw):
        raise KeyError("oops")

    monkeypatch.setattr(prefs, "cache_dir_for", lambda context=None: str(tmp_path / "cache"))
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL) == {"FINISHED"}
    monkeypatch.setattr(config, "load", broken)
    look = tmp_path / "look.toml"
    look.write_text("")
    with pytest.raises(RuntimeError, match="unexpected error: KeyError.*Debug in the add-on preferences"):
        bpy.ops.npr_anatomy.load_look(filepath=str(look))
    assert "Traceback" not in capfd.readouterr().err
    monkeypatch.setattr(prefs, "debug", lambda context=None: True)
    with pytest.raises(RuntimeError, match="unexpected error: KeyError"):
        bpy.ops.npr_anatomy.load_look(filepath=str(look))
    assert "Traceback" in capfd.readouterr().err


def test_a_lit_sphere_must_be_a_square_image(tmp_path):
    """A look file's sphere that is not square, and the same image chosen in the panel (the material's
    loader): one line naming the field, the file and why."""
    from PIL import Image

    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.model import LookError
    from shader_nodes.images import load_image

    Image.new("RGB", (64, 32), (200, 100, 50)).save(tmp_path / "wide.png")
    Image.new("RGB", (32, 32), (200, 100, 50)).save(tmp_path / "square.png")
    look = tmp_path / "look.toml"
    look.write_text(
        '[[look.levels]]\nname = "bone"\nshading = "MATCAP"\n[look.levels.matcap]\nspheres = 2\n'
        'sphere = "square.png"\nsphere_2 = "wide.png"\n'
    )
    with pytest.raises(
        LookError,
        match=r"levels.bone.matcap.sphere_2: .*wide.png is 64x32 pixels; a lit sphere is "
        "a square image",
    ):
        config.load(look, need_scan=False)
    with pytest.raises(LookError, match="lit sphere: .*wide.png is 64x32"):
        load_image(str(tmp_path / "wide.png"), "lit sphere", square=True)
    look.write_text(look.read_text().replace('"wide.png"', '"square.png"'))
    assert config.load(look, need_scan=False).look.levels[0].matcap.sphere_2 == str(tmp_path / "square.png")


def test_user_images_are_linked_not_packed_and_outside_looks_are_refused_by_load_look(addon, tmp_path, monkeypatch):
    from PIL import Image

    from npr_anatomy_addon.ui import prefs

    monkeypatch.setattr(prefs, "cache_dir_for", lambda context=None: str(tmp_path / "cache"))
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL) == {"FINISHED"}
    obj = bpy.context.active_object
    looks = tmp_path / "looks"
    looks.mkdir()
    Image.new("RGB", (64, 32), (200, 100, 50)).save(looks / "mine.png")
    assert bpy.ops.npr_anatomy.load_look(filepath=str(xtoon_look(looks, "mine.png"))) == {"FINISHED"}
    img = next(i for i in bpy.data.images if i.filepath and i.filepath.endswith("mine.png"))
    assert img.packed_file is None, "a user's image is never packed silently"
    shipped = xtoon_look(tmp_path, "charcoal")
    assert bpy.ops.npr_anatomy.load_look(filepath=str(shipped)) == {"FINISHED"}
    assert next(i for i in bpy.data.images if i.filepath.endswith("charcoal.png")).packed_file is not None
    before = obj.npr_anatomy.look.levels[0].xtoon.texture
    with pytest.raises(RuntimeError, match="outside its own folder.*allow outside files in the add-on preferences"):
        bpy.ops.npr_anatomy.load_look(filepath=str(xtoon_look(looks, "/etc/hostname")))
    assert obj.npr_anatomy.look.levels[0].xtoon.texture == before, "nothing changed"
