# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading every supported format, geometry and intensity rules, on real scans."""

from __future__ import annotations

import numpy as np
import pytest
import SimpleITK as sitk
from support.paths import HEAD, HEAD_SMALL, shared

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.io.readers import list_dicom_series, orientation_direction, read_scan
from npr_anatomy_addon.volume.normalise import compute_grids, intensity_mapping


def _write_dicom_series(image, folder, series_uid, description):
    """Write ``image`` (int16) as a CT DICOM series, one file per slice, with GDCM."""
    folder.mkdir(parents=True, exist_ok=True)
    writer = sitk.ImageFileWriter()
    writer.KeepOriginalImageUIDOn()
    direction = image.GetDirection()
    for z in range(image.GetDepth()):
        sl = image[:, :, z]
        pos = image.TransformIndexToPhysicalPoint((0, 0, z))
        tags = {
            "0008|0060": "CT",
            "0020|000e": series_uid,
            "0008|103e": description,
            "0020|0013": str(z + 1),
            "0020|0032": "\\".join(map(str, pos)),
            "0020|0037": "\\".join(map(str, direction[0:3] + direction[3:6])),
            "0018|0050": str(image.GetSpacing()[2]),
            "0028|1052": "0",
            "0028|1053": "1",
            "0008|0018": f"{series_uid}.{z + 1}",
            "0020|000d": "1.2.826.0.1.3680043.2.1125.1",
        }
        for k, v in tags.items():
            sl.SetMetaData(k, v)
        writer.SetFileName(str(folder / f"slice{z:03d}.dcm"))
        writer.Execute(sl)


@pytest.mark.parametrize("ext", [".mha", ".nrrd", ".nii.gz", ".nii", ".nhdr"])
def test_formats_round_trip_real_scan(tmp_path, ext):
    """The small head written in each format reads back with the same voxels and geometry."""
    ref = sitk.ReadImage(HEAD_SMALL)
    path = tmp_path / f"head{ext}"
    sitk.WriteImage(ref, str(path))
    scan = read_scan(path)
    assert scan.size == (64, 64, 93)
    assert np.allclose(scan.spacing, (3.2, 3.2, 1.5), atol=1e-4)
    assert np.array_equal(sitk.GetArrayViewFromImage(scan.image), sitk.GetArrayViewFromImage(ref))


def test_shared_formats_read():
    """The real files as distributed: MetaImage .mhd/.raw and .mha, NRRD .nhdr, NIfTI .nii.gz, DICOM."""
    assert read_scan(HEAD_SMALL).size == (64, 64, 93)
    head = read_scan(HEAD)
    assert head.size == (256, 256, 113) and head.spacing == (1.0, 1.0, 2.0)
    tooth = read_scan(shared("ct_tooth", "tooth.nhdr"))
    assert tooth.size == (103, 94, 161) and not tooth.calibrated_hu
    abdomen = read_scan(shared("ct_abdomen", "example_ct.nii.gz"))
    assert abdomen.size == (122, 101, 112) and abdomen.calibrated_hu
    slab = read_scan(shared("ct_abdomen", "dicom_slab"))
    assert slab.size == (512, 512, 20) and slab.calibrated_hu and slab.modality == "CT"
    assert np.allclose(slab.spacing, (0.9765625, 0.9765625, 2.0))


def test_dicom_folder_with_two_series_picks_largest_or_named(tmp_path):
    head = sitk.ReadImage(HEAD_SMALL)
    big = sitk.Cast(head[:, :, 10:40], sitk.sitkInt16) - 1024
    small = sitk.Cast(head[:, :, 50:58], sitk.sitkInt16) - 1024
    folder = tmp_path / "dicom"
    _write_dicom_series(big, folder / "a", "1.2.826.0.1.3680043.2.1125.10", "big series")
    _write_dicom_series(small, folder / "b", "1.2.826.0.1.3680043.2.1125.20", "small series")
    for sub in ("a", "b"):
        for f in (folder / sub).iterdir():
            f.rename(folder / f"{sub}_{f.name}")
        (folder / sub).rmdir()
    series = list_dicom_series(folder)
    assert [s[1] for s in series] == [30, 8]
    assert read_scan(folder).size == (64, 64, 30)
    chosen = read_scan(folder, series_id="1.2.826.0.1.3680043.2.1125.20")
    assert chosen.size == (64, 64, 8) and chosen.calibrated_hu
    # a single slice file names its folder
    one = next(folder.glob("b_*.dcm"))
    assert read_scan(one).size == (64, 64, 30)


def _object_points(grids, mask):
    z, y, x = np.nonzero(mask)
    idx = np.stack([x, y, z, np.ones_like(x)]).astype(np.float64)
    return (grids.index_to_object @ idx)[:3].T


def test_head_stands_upright_facing_front():
    """Blender axes: +Z superior, -Y anterior. Teeth (densest) lie in front of and below the skull."""
    scan = read_scan(HEAD, orientation="LPI")
    grids = compute_grids(scan, ImportSettings(orientation="LPI"))
    head = _object_points(grids, grids.density > 0.3).mean(axis=0)
    skull_top = _object_points(grids, grids.density > 0.5)[:, 2].max()
    teeth = _object_points(grids, grids.density > 0.99).mean(axis=0)
    assert teeth[1] < head[1] - 0.02, "teeth must be anterior (-Y) of the head's centre"
    assert teeth[2] < head[2] - 0.02, "teeth must be below the head's centre"
    assert skull_top > head[2] + 0.06


def test_patient_orientation_from_nifti_keeps_spine_posterior():
    """NIfTI carries a real (RAS-flipped) direction: vertebrae must come out posterior (+Y)."""
    scan = read_scan(shared("ct_abdomen", "example_ct.nii.gz"))
    grids = compute_grids(scan, ImportSettings())
    body = _object_points(grids, grids.density > 0.33)
    bone = _object_points(grids, grids.density > 0.5)
    assert bone[:, 1].mean() > body[:, 1].mean() + 0.01
    # left/right symmetric: the body's centre sits near x = 0 after centring
    assert abs(body[:, 0].mean()) < 0.03


def test_anisotropic_voxels_keep_real_proportions():
    scan = read_scan(HEAD, orientation="LPI")
    grids = compute_grids(scan, ImportSettings(orientation="LPI"))
    m = grids.index_to_object
    assert np.allclose(np.linalg.norm(m[:3, :3], axis=0), [0.001, 0.001, 0.002])
    size = np.abs(m[:3, :3] @ np.array([256, 256, 113]))
    assert np.allclose(size, [0.256, 0.256, 0.226])


def test_orientation_codes():
    assert np.array_equal(orientation_direction("LPS"), np.eye(3))
    assert np.array_equal(orientation_direction("LPI")[:, 2], [0, 0, -1])
    for bad in ("LPX", "LLS", "LP"):
        with pytest.raises(ValueError):
            orientation_direction(bad)


def test_intensity_rules():
    """HU window for calibrated CT, robust percentiles for scanner numbers; both stored."""
    abdomen = read_scan(shared("ct_abdomen", "example_ct.nii.gz"))
    m = intensity_mapping(abdomen, ImportSettings())
    assert (m.mode, m.low, m.high, m.unit) == ("HU", -1024.0, 1700.0, "HU")
    assert m.to_density(-1024) == 0 and m.to_density(1700) == 1
    assert abs(float(m.to_original(m.to_density(40.0))) - 40.0) < 1e-9
    head = read_scan(HEAD)
    m2 = intensity_mapping(head, ImportSettings())
    assert m2.mode == "PERCENTILE" and m2.low == 0.0 and 2600 < m2.high < 2800
    # soft tissue of the uncalibrated head lands where 0-60 HU land in the HU window
    soft_hu = float(m.to_density(30.0))
    soft_head = float(m2.to_density(1080.0))
    assert abs(soft_head - soft_hu) < 0.04


def test_normals_point_out_of_dense_tissue():
    scan = read_scan(HEAD_SMALL, orientation="LPI")
    grids = compute_grids(scan, ImportSettings(orientation="LPI"))
    edge = grids.gradient > 0.5
    pts = _object_points(grids, edge)
    n = grids.normal[edge].astype(np.float32)  # stored as half floats, like the grid
    # the normal vector's length is the normalised gradient magnitude (pipeline 7)
    assert np.allclose(np.minimum(np.linalg.norm(n, axis=1), 1.0), grids.gradient[edge], atol=1e-6)
    assert grids.gradient[edge].min() > 0.5
    n = n / np.linalg.norm(n, axis=1)[:, None]
    centre = _object_points(grids, grids.density > 0.3).mean(axis=0)
    outward = np.einsum("ij,ij->i", n, pts - centre) > 0
    assert outward.mean() > 0.6
    # at the first tissue met coming in from either side (the outer skin), the normal faces the air
    d, nx = grids.density, grids.normal[..., 0]  # object +X = index +x (LPI keeps x)
    hit = d > 0.3
    rows = hit.any(axis=2)
    rows[:4], rows[-4:] = False, False
    z, y = np.nonzero(rows)
    first = hit[z, y].argmax(axis=1)
    last = d.shape[2] - 1 - hit[z, y][:, ::-1].argmax(axis=1)
    assert len(z) > 1000
    assert (nx[z, y, first] < 0).mean() > 0.95
    assert (nx[z, y, last] > 0).mean() > 0.95
    assert 0 <= grids.gradient.min() and grids.gradient.max() <= 1
