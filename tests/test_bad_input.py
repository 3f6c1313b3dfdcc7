# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input: a clear message naming the file and the problem; the scene and the user's files untouched."""

from __future__ import annotations

import os

import bpy
import numpy as np
import pytest
import SimpleITK as sitk
from conftest import HEAD_SMALL, copy_sample, scene_counts, tree_digest

from npr_anatomy_addon.errors import CacheError, ScanError
from npr_anatomy_addon.import_settings import ImportSettings
from npr_anatomy_addon.pipeline import prepare_volume
from npr_anatomy_addon.scan_io import read_scan


def _expect_scan_error(path, *words, **kw):
    with pytest.raises(ScanError) as info:
        read_scan(path, **kw)
    msg = str(info.value)
    assert os.path.basename(str(path).rstrip("/")) in msg, msg
    for w in words:
        assert w in msg, msg
    return msg


def test_truncated_raw(tmp_path):
    src = copy_sample(tmp_path)
    with open(src / "headsq.raw", "r+b") as fh:
        fh.truncate(500_000)
    msg = _expect_scan_error(src / "headsq.mhd", "truncated", "500000", "761856")
    assert "headsq.raw" in msg


def test_header_that_lies_about_sizes(tmp_path):
    src = copy_sample(tmp_path)
    hdr = src / "headsq.mhd"
    hdr.write_text(hdr.read_text().replace("DimSize = 64 64 93", "DimSize = 128 128 93"))
    _expect_scan_error(hdr, "truncated", "128x128x93")
    # NRRD detached header with a wrong type (4-byte ints over 2-byte data)
    nhdr = src / "head.nhdr"
    nhdr.write_text("NRRD0004\ntype: int\ndimension: 3\nsizes: 64 64 93\nspacings: 3.2 3.2 1.5\n"
                    "encoding: raw\nendian: little\ndata file: headsq.raw\n")
    _expect_scan_error(nhdr, "truncated", "int")


def test_missing_data_file(tmp_path):
    src = copy_sample(tmp_path)
    os.remove(src / "headsq.raw")
    _expect_scan_error(src / "headsq.mhd", "missing", "headsq.raw")


def test_2d_image(tmp_path):
    path = tmp_path / "slice.mha"
    sitk.WriteImage(sitk.ReadImage(HEAD_SMALL)[:, :, 40], str(path))
    _expect_scan_error(path, "2D image", "64x64")


def test_single_slice_volume_is_2d(tmp_path):
    path = tmp_path / "one.nii.gz"
    sitk.WriteImage(sitk.ReadImage(HEAD_SMALL)[:, :, 40:41], str(path))
    _expect_scan_error(path, "2D image")


def test_4d_series(tmp_path):
    vols = [sitk.ReadImage(HEAD_SMALL)[:, :, 0:20] for _ in range(3)]
    path = tmp_path / "series4d.nii.gz"
    sitk.WriteImage(sitk.JoinSeries(vols), str(path))
    _expect_scan_error(path, "4D series", "3 volumes")


def test_nan_and_inf_are_reported_and_replaced(tmp_path):
    arr = sitk.GetArrayFromImage(sitk.ReadImage(HEAD_SMALL)).astype(np.float32)
    arr[10:12] = np.nan
    arr[50, 5, 5] = np.inf
    img = sitk.GetImageFromArray(arr)
    path = tmp_path / "nan.mha"
    sitk.WriteImage(img, str(path))
    scan = read_scan(path)
    assert len(scan.warnings) == 1 and "nan.mha" in scan.warnings[0] and "NaN/Inf" in scan.warnings[0]
    assert np.isfinite(sitk.GetArrayViewFromImage(scan.image)).all()
    arr[:] = np.nan
    sitk.WriteImage(sitk.GetImageFromArray(arr), str(path))
    _expect_scan_error(path, "only NaN/Inf")


def test_constant_image(tmp_path):
    path = tmp_path / "flat.mha"
    sitk.WriteImage(sitk.Image(32, 32, 32, sitk.sitkInt16) + 7, str(path))
    _expect_scan_error(path, "same value", "7")


def test_missing_file(tmp_path):
    _expect_scan_error(tmp_path / "nothing.mhd", "file not found")


def test_unreadable_garbage_file(tmp_path):
    path = tmp_path / "garbage.mha"
    path.write_bytes(b"\x00\x01 this is not a scan" * 100)
    _expect_scan_error(path, "not a valid MetaImage")
    other = tmp_path / "notes.txt"
    other.write_text("hello")
    _expect_scan_error(other, "not a scan format")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root can read any file")
def test_file_without_read_permission(tmp_path):
    src = copy_sample(tmp_path)
    os.chmod(src / "headsq.mhd", 0)
    _expect_scan_error(src / "headsq.mhd", "permission denied")


def test_empty_dicom_folder(tmp_path):
    folder = tmp_path / "empty_dicom"
    folder.mkdir()
    _expect_scan_error(folder, "no DICOM series")
    (folder / "readme.txt").write_text("not dicom")
    _expect_scan_error(folder, "no DICOM series")


def test_unknown_dicom_series(tmp_path):
    from conftest import shared

    _expect_scan_error(shared("ct_abdomen", "dicom_slab"), "not in this folder", series_id="1.2.3")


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
        from npr_anatomy_addon import prefs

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


def test_settings_out_of_range_are_named():
    from npr_anatomy_addon.look import LookError

    with pytest.raises(LookError, match="hu_high"):
        ImportSettings(hu_low=100, hu_high=0).validate()
    with pytest.raises(LookError, match="orientation"):
        ImportSettings(orientation="XYZ").validate()
    with pytest.raises(LookError, match="unknown key.*'scael'"):
        ImportSettings.from_dict({"scael": 1})


def test_values_beyond_float32_keep_their_order(tmp_path):
    """float64 1e300 and float32 3e38 scans: the mapping is done before the cast, so the sphere is dense
    and the air empty (before: inf, then nothing)."""
    from bad_corpus import _float_image

    from npr_anatomy_addon.volume import compute_grids

    for scale, dtype in ((1e300, np.float64), (3e38, np.float32), (-1e300, np.float64)):
        path = tmp_path / "big.mha"
        sitk.WriteImage(_float_image(scale, dtype), str(path))
        grids = compute_grids(read_scan(path), ImportSettings())
        centre, corner = grids.density[6, 8, 8], grids.density[0, 0, 0]
        dense, air = (centre, corner) if scale > 0 else (corner, centre)
        assert np.isfinite(grids.density).all() and dense > 0.9 and air < 0.1, (scale, centre, corner)


def test_unicode_data_file_and_misnamed_metaimage_are_read(tmp_path):
    from bad_corpus import _mhd_unicode_data, _named_dcm

    scan = read_scan(_mhd_unicode_data(tmp_path)[0])
    assert scan.size == (16, 16, 12)
    scan = read_scan(_named_dcm(tmp_path)[0])
    assert scan.size == (16, 16, 12) and "is a MetaImage file" in scan.warnings[0]


def test_debug_flag_shows_the_traceback_of_an_unexpected_failure(tmp_path, capsys, monkeypatch):
    from npr_anatomy_addon import __main__ as cli
    from npr_anatomy_addon import pipeline

    def broken(*a, **kw):
        raise TypeError("a bug")

    monkeypatch.setattr(pipeline, "prepare_volume", broken)
    assert cli.main(["import", HEAD_SMALL, "--cache-dir", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.strip().splitlines() == ["npr_anatomy: error: unexpected error: TypeError: a bug (run again with "
                                        "--debug for the details)"]
    assert cli.main(["import", HEAD_SMALL, "--cache-dir", str(tmp_path), "--debug"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().endswith("npr_anatomy: error: unexpected error: TypeError: a bug")


def test_an_operator_reports_an_unexpected_failure_in_words(addon, tmp_path, capfd, monkeypatch):
    from npr_anatomy_addon import config, prefs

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


def _xtoon_look(folder, texture):
    path = folder / "look.toml"
    path.write_text(f'[[look.levels]]\nname = "bone"\nshading = "XTOON"\n[look.levels.xtoon]\ntexture = "{texture}"\n')
    return path


def test_look_images_resolve_against_the_look_folder_and_stay_inside(tmp_path, monkeypatch):
    from PIL import Image

    from npr_anatomy_addon import config
    from npr_anatomy_addon.look import LookError

    looks = tmp_path / "looks"
    (looks / "tones").mkdir(parents=True)
    Image.new("RGB", (64, 32), (200, 100, 50)).save(looks / "tones" / "mine.png")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)       # not the working folder: the look's own
    ill = config.load(_xtoon_look(looks, "tones/mine.png"), need_scan=False)
    assert ill.look.levels[0].xtoon.texture == str(looks / "tones" / "mine.png")
    # saved again, the path is relative to the new look's folder
    config.save(ill, looks / "again.toml")
    assert 'texture = "tones/mine.png"' in (looks / "again.toml").read_text()
    Image.new("RGB", (8, 8)).save(tmp_path / "private.png")
    outside = _xtoon_look(looks, str(tmp_path / "private.png"))
    with pytest.raises(LookError, match="outside its own folder"):
        config.load(outside, need_scan=False)
    ill = config.load(outside, need_scan=False, allow_outside=True)
    assert ill.look.levels[0].xtoon.texture == str(tmp_path / "private.png")
    (looks / "link.png").symlink_to(tmp_path / "private.png")    # a link out of the folder is outside too
    with pytest.raises(LookError, match="outside its own folder"):
        config.load(_xtoon_look(looks, "link.png"), need_scan=False)


def test_a_lit_sphere_must_be_a_square_image(tmp_path):
    """A look file's sphere that is not square, and the same image chosen in the panel (the material's
    loader): one line naming the field, the file and why."""
    from PIL import Image

    from npr_anatomy_addon import config
    from npr_anatomy_addon.look import LookError
    from shader_nodes.images import load_image

    Image.new("RGB", (64, 32), (200, 100, 50)).save(tmp_path / "wide.png")
    Image.new("RGB", (32, 32), (200, 100, 50)).save(tmp_path / "square.png")
    look = tmp_path / "look.toml"
    look.write_text('[[look.levels]]\nname = "bone"\nshading = "MATCAP"\n[look.levels.matcap]\nspheres = 2\n'
                    'sphere = "square.png"\nsphere_2 = "wide.png"\n')
    with pytest.raises(LookError, match=r"levels.bone.matcap.sphere_2: .*wide.png is 64x32 pixels; a lit sphere is "
                                        "a square image"):
        config.load(look, need_scan=False)
    with pytest.raises(LookError, match="lit sphere: .*wide.png is 64x32"):
        load_image(str(tmp_path / "wide.png"), "lit sphere", square=True)
    look.write_text(look.read_text().replace('"wide.png"', '"square.png"'))
    assert config.load(look, need_scan=False).look.levels[0].matcap.sphere_2 == str(tmp_path / "square.png")


def test_user_images_are_linked_not_packed_and_outside_looks_are_refused_by_load_look(addon, tmp_path,
                                                                                       monkeypatch):
    from PIL import Image

    from npr_anatomy_addon import prefs

    monkeypatch.setattr(prefs, "cache_dir_for", lambda context=None: str(tmp_path / "cache"))
    assert bpy.ops.npr_anatomy.import_scan(filepath=HEAD_SMALL) == {"FINISHED"}
    obj = bpy.context.active_object
    looks = tmp_path / "looks"
    looks.mkdir()
    Image.new("RGB", (64, 32), (200, 100, 50)).save(looks / "mine.png")
    assert bpy.ops.npr_anatomy.load_look(filepath=str(_xtoon_look(looks, "mine.png"))) == {"FINISHED"}
    img = next(i for i in bpy.data.images if i.filepath and i.filepath.endswith("mine.png"))
    assert img.packed_file is None, "a user's image is never packed silently"
    shipped = _xtoon_look(tmp_path, "charcoal")
    assert bpy.ops.npr_anatomy.load_look(filepath=str(shipped)) == {"FINISHED"}
    assert next(i for i in bpy.data.images if i.filepath.endswith("charcoal.png")).packed_file is not None
    before = obj.npr_anatomy.look.levels[0].xtoon.texture
    with pytest.raises(RuntimeError, match="outside its own folder.*allow outside files in the add-on preferences"):
        bpy.ops.npr_anatomy.load_look(filepath=str(_xtoon_look(looks, "/etc/hostname")))
    assert obj.npr_anatomy.look.levels[0].xtoon.texture == before, "nothing changed"


def test_levels_listed_upwards_are_put_densest_first_and_the_bad_level_lists_are_refused(tmp_path):
    """The documented meaning of a config's level order: levels merge by name and sort themselves densest first
    (the first is the focus); an empty list, or a last level that does not start at 0, is refused in words."""
    from npr_anatomy_addon import config
    from npr_anatomy_addon.look import LookError

    path = tmp_path / "up.toml"
    path.write_text('[[look.levels]]\nname = "skin"\nmin_density = 0.0\n[[look.levels]]\nname = "enamel"\n'
                    'min_density = 0.9\n')
    assert [lv.name for lv in config.load(path, need_scan=False).look.levels] == ["enamel", "bone", "skin"]
    path.write_text("[look]\nlevels = []\n")
    with pytest.raises(LookError, match=r"up.toml: look.levels: an empty list"):
        config.load(path, need_scan=False)
    path.write_text('[[look.levels]]\nname = "bone"\nenabled = false\n[[look.levels]]\nname = "skin"\n'
                    'min_density = 0.5\n')
    with pytest.raises(LookError, match=r"up.toml: .*the last level must start at 0 .*got 0.5"):
        config.load(path, need_scan=False)
