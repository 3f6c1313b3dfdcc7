# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad scans, without Blender: a clear message naming the file and the problem (damaged, lying and
degenerate files, DICOM folders without the series), out-of-range import settings, extreme values."""

from __future__ import annotations

import os

import numpy as np
import pytest
import SimpleITK as sitk
from support.bad_corpus import _float_image, _mhd_unicode_data, _named_dcm
from support.paths import HEAD_SMALL, copy_sample, shared

from npr_anatomy_addon.core.errors import LookError, ScanError
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.io.readers import read_scan
from npr_anatomy_addon.volume.normalise import compute_grids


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
    nhdr.write_text(
        "NRRD0004\ntype: int\ndimension: 3\nsizes: 64 64 93\nspacings: 3.2 3.2 1.5\n"
        "encoding: raw\nendian: little\ndata file: headsq.raw\n"
    )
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

    _expect_scan_error(shared("ct_abdomen", "dicom_slab"), "not in this folder", series_id="1.2.3")


def test_settings_out_of_range_are_named():

    with pytest.raises(LookError, match="hu_high"):
        ImportSettings(hu_low=100, hu_high=0).validate()
    with pytest.raises(LookError, match="orientation"):
        ImportSettings(orientation="XYZ").validate()
    with pytest.raises(LookError, match="unknown key.*'scael'"):
        ImportSettings.from_dict({"scael": 1})


def test_values_beyond_float32_keep_their_order(tmp_path):
    """float64 1e300 and float32 3e38 scans: the mapping is done before the cast, so the sphere is dense
    and the air empty (before: inf, then nothing)."""

    for scale, dtype in ((1e300, np.float64), (3e38, np.float32), (-1e300, np.float64)):
        path = tmp_path / "big.mha"
        sitk.WriteImage(_float_image(scale, dtype), str(path))
        grids = compute_grids(read_scan(path), ImportSettings())
        centre, corner = grids.density[6, 8, 8], grids.density[0, 0, 0]
        dense, air = (centre, corner) if scale > 0 else (corner, centre)
        assert np.isfinite(grids.density).all() and dense > 0.9 and air < 0.1, (scale, centre, corner)


def test_unicode_data_file_and_misnamed_metaimage_are_read(tmp_path):

    scan = read_scan(_mhd_unicode_data(tmp_path)[0])
    assert scan.size == (16, 16, 12)
    scan = read_scan(_named_dcm(tmp_path)[0])
    assert scan.size == (16, 16, 12) and "is a MetaImage file" in scan.warnings[0]
