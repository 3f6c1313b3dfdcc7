# SPDX-License-Identifier: GPL-3.0-or-later
"""The normals are computed a slab of slices at a time, as half floats (half the import's memory; a scan of
one slab: float32, finished from the filter's output; several: finished as the grid is built), over the
tissue's box and a halo around it (the air beyond is never filtered):
the same grid as filtering the whole volume at once in float32 (the way before), within half-float
precision -- the precision the grid is saved in -- for any slab size, spacing and direction."""

from __future__ import annotations

import numpy as np
import SimpleITK as sitk

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.io.readers import Scan
from npr_anatomy_addon.volume import gradients
from npr_anatomy_addon.volume import normalise as volume
from npr_anatomy_addon.volume.open_faces import open_faces

HALF_AT_ONE = 2.0**-10  # a half float's spacing just below 1 (a normal's largest components)


def _scan(spacing=(0.8, 0.8, 2.0), oblique=True, n=48, nz=40) -> Scan:
    """A CT-like ball with a dense shell and noise, on an anisotropic, obliquely oriented grid (``n``: a wider
    grid leaves air around the ball, which is not filtered)."""
    rng = np.random.default_rng(3)
    z, y, x = np.indices((nz, n, n), dtype=np.float32)
    r = np.sqrt(((z - nz / 2) * spacing[2]) ** 2 + ((y - n / 2) * spacing[1]) ** 2 + ((x - n / 2) * spacing[0]) ** 2)
    hu = np.where(r < 17, 40.0, -1000.0) + np.where((r > 13) & (r < 16), 1000.0, 0.0)
    hu += rng.normal(0, 30, hu.shape) * (r < 17)
    img = sitk.GetImageFromArray(hu.astype(np.int16))
    img.SetSpacing(spacing)
    if oblique:
        c, s = np.cos(0.4), np.sin(0.4)
        img.SetDirection((c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0))
    return Scan(img, "ball.mha", calibrated_hu=True, modality="CT", value_min=-1000.0, value_max=2000.0)


def _whole_volume_normals(scan: Scan, settings: ImportSettings) -> tuple:
    """The reference: the whole volume filtered at once in float32, normalised by the 99.5th percentile
    of the active magnitudes and clipped (what the import computed before slabs and half floats)."""
    mapping = volume.intensity_mapping(scan, settings)
    density = volume.normalised(sitk.GetArrayViewFromImage(scan.image), mapping)
    active = volume._dilate(density >= np.float32(settings.air_threshold))
    img = sitk.GetImageFromArray(density)
    img.CopyInformation(scan.image)
    f = sitk.GradientRecursiveGaussianImageFilter()
    f.SetSigma(float(settings.smoothing) * min(scan.image.GetSpacing()))
    f.SetUseImageDirection(True)
    f.SetNormalizeAcrossScale(False)
    g = -sitk.GetArrayFromImage(f.Execute(img))
    mag = np.sqrt((g.astype(np.float64) ** 2).sum(-1))
    g99 = np.percentile(mag[active], 99.5)
    scale = np.minimum(1.0 / g99, 1.0 / np.maximum(mag, 1e-30))
    # and no normals at the box's faces (the field of view's end is no surface: ``volume.open_faces``)
    return open_faces(np.where(active[..., None], g * scale[..., None], 0.0)), g99


def test_normals_match_whole_volume_filtering_within_half_precision(monkeypatch):
    settings = ImportSettings()
    for scan in (_scan(), _scan((0.5, 0.5, 0.5), oblique=False), _scan((1.0, 1.0, 1.0), False, 64, 56)):
        ref, g99 = _whole_volume_normals(scan, settings)
        for slab in (gradients.SLAB_VOXELS, 48 * 48 * 12):  # one slab; slabs of 12 slices, halo included
            monkeypatch.setattr(gradients, "SLAB_VOXELS", slab)
            grids = volume.compute_grids(scan, settings)
            # one slab: float32 normals; slabs: half floats, finished when the grid is built
            assert grids.normal.dtype == (np.float32 if grids.density.size <= slab else np.float16)
            assert (grids.normal_factor is None) == (grids.density.size <= slab)
            assert abs(grids.gradient_scale - g99) <= 1e-4 * g99
            saved = grids.finished_normal().astype(np.float16)  # the grid's values, as the .vdb holds them
            err = np.abs(saved.astype(np.float64) - ref)
            # one half-float step at the largest values: the rounding of a value computed in float32
            assert err.max() <= HALF_AT_ONE, (scan.spacing, slab, err.max())
            assert np.percentile(err, 99.9) <= HALF_AT_ONE / 2


def test_slabs_cover_every_slice_and_keep_air_empty(monkeypatch):
    monkeypatch.setattr(gradients, "SLAB_VOXELS", 48 * 48 * 9)
    scan = _scan()
    grids = volume.compute_grids(scan, ImportSettings())
    length = np.sqrt((grids.finished_normal() ** 2).sum(-1))
    shell = grids.density > 0.5
    assert (length[shell].min() > 0) and length.max() <= 1.0 + HALF_AT_ONE
    assert not np.any(grids.normal[:3, :3, :3]) and not np.any(grids.density[:3, :3, :3])  # air: 0 (inactive)
    edges = (length > 0.5).sum(axis=(1, 2))
    assert (edges[(grids.density > 0.5).any(axis=(1, 2))] > 0).all()  # no slab left out


def test_normals_of_a_scan_its_tissue_fills_match_whole_volume_filtering():
    """Tissue up to every face of the scan (the filter's output covers the scan and becomes the normals, its
    input the lengths): the same normals as the whole-volume reference, the air between the ball and the box's
    corners 0, for index axes along the patient's and for index axes swapped and turned (a permutation
    applied in place)."""
    settings = ImportSettings()
    for direction in (
        None,
        (0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        (0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0),
    ):
        scan = _scan((0.8, 0.8, 0.8), oblique=False, n=40, nz=36)  # the ball (17 mm) reaches every face
        if direction is not None:
            scan.image.SetDirection(direction)
        ref, g99 = _whole_volume_normals(scan, settings)
        grids = volume.compute_grids(scan, settings)
        assert grids.normal.dtype == np.float32 and grids.normal.shape == scan.image.GetSize()[::-1] + (3,)
        assert abs(grids.gradient_scale - g99) <= 1e-4 * g99
        err = np.abs(grids.normal.astype(np.float16).astype(np.float64) - ref)
        assert err.max() <= HALF_AT_ONE, (direction, err.max())
        air = ~volume._dilate(grids.density > 0)
        assert air[0, 0, 0] and not np.any(grids.normal[air])
