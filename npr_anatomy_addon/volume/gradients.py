# SPDX-License-Identifier: GPL-3.0-or-later
"""The normal grid of a density volume: -grad(density) (recursive Gaussian), a slab of slices at a time,
as half floats, its length the gradient magnitude normalised by its 99.5th percentile (``normalise``
explains the grids). Pure numpy/SimpleITK, no Blender."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..io.headers import itk
from ..io.import_settings import ImportSettings
from .half_floats import to_half

if TYPE_CHECKING:  # for the annotation only: normalise imports this module
    from .normalise import Progress

# Gradients are computed a slab of z slices at a time (the recursive Gaussian's support is a few sigmas:
# each slab is padded by HALO_SIGMAS sigmas, which reproduces the whole-volume filter to well within
# half-float precision, see tests) so that no full-size float32 vector temporaries exist: the result is
# a half-float array, 6 bytes per voxel instead of the 12 + 12 + 8 of whole-volume filtering.
# The filter's own buffers cost ~40 bytes per slab voxel: 8M voxels keeps them near 0.35 GB (512^3: 15.6 B/voxel
# peak, bench_import) at ~15% more filtering than 16M slabs (17.4 B/voxel).
# A scan of one slab (most scans) gets its normals finished from the filter's output in the same pass; a
# bigger one keeps the prescaled gradient as half floats until the percentile over all slabs is known.
SLAB_VOXELS = 8 << 20  # voxels per slab, halo included (a small scan is one slab: no halo at all)
HALO_SIGMAS = 6.0
PERCENTILE_SAMPLE = 4_000_000  # at most this many active magnitudes for the gradient scale's percentile
FINISH_VOXELS = 1 << 20  # voxels per step when turning gradients into normals (bounds the temporaries)


def normals(
    density: np.ndarray, image: Any, settings: ImportSettings, active: np.ndarray, progress: Progress, clip: bool = True
) -> tuple:
    """The normal grid of ``density``: -grad(density) in LPS components, 0 outside ``active``, its
    direction times min(1, |grad| / scale) with scale the 99.5th percentile of |grad| over a sample of the
    active voxels (every k-th in C order, at most PERCENTILE_SAMPLE), as half floats (float32 for a scan of
    one slab): ``(normal, scale)``.
    Without ``clip``, unit normals (and scale 1)."""
    sitk = itk()
    nz = density.shape[0]
    spacing = image.GetSpacing()
    sigma_mm = float(settings.smoothing) * min(spacing)
    slice_voxels = max(1, density[0].size)
    halo = int(np.ceil(HALO_SIGMAS * sigma_mm / spacing[2])) + 1
    core = nz if nz * slice_voxels <= SLAB_VOXELS else max(8, SLAB_VOXELS // slice_voxels - 2 * halo)
    # |grad| <= ~2 / spacing: a power of two keeps the half floats of a slab far inside half range and tiny
    # gradients out of its subnormals until they are finished
    prescale = np.float32(2.0 ** np.floor(np.log2(8192.0 * min(spacing))))
    # one slab: float32 normals, finished from the filter's output, no more memory than that output and
    # no half-float cast here (the grid's own save rounds them to half floats, once)
    out = np.empty(density.shape + (3,), dtype=np.float32 if core >= nz else np.float16)
    every = max(1, int(np.count_nonzero(active)) // PERCENTILE_SAMPLE)
    seen, picked = 0, []
    filt, axes = _gradient_filter(image, sigma_mm)
    if core >= nz:
        progress.watch_filter(filt)  # one slab: the filter's own progress, and cancelling aborts it
    for z0 in range(0, nz, core):
        z1 = min(nz, z0 + core)
        a, b = (max(0, z0 - halo), min(nz, z1 + halo)) if core < nz else (0, nz)
        grad_img = _filter_slab(filt, density, image, a, b, progress)
        # a view of the filter's buffer (no copy), [z, y, x, 3] float32, components along the index axes
        # when ``axes`` gives their LPS signs (a signed permutation, applied while finishing)
        grad = sitk.GetArrayViewFromImage(grad_img)[z0 - a : z1 - a]
        act = active[z0:z1]
        mags = np.sqrt(np.einsum("...i,...i->...", grad, grad))
        if clip:
            m = mags[act]
            picked.append(m[(-seen) % every :: every])
            seen += m.size
            del m
        if core >= nz:  # one slab: finished here
            scale = _scale(picked) if clip else np.float32(1.0)
            _finish(grad, mags, act, axes, -1.0, np.float32(1.0 / scale) if clip else None, out)
            return out, float(scale)
        _finish(grad, None, act, axes, -prescale, None, out[z0:z1])  # -grad * prescale
        del grad, mags, grad_img
        progress.update(z1 / nz)
    scale = _scale(picked) if clip else np.float32(1.0)
    _finish_in_place(out, np.float32(1.0 / (scale * prescale)) if clip else None)
    return out, float(scale)


def _finish_in_place(out: np.ndarray, inv: Any) -> None:
    """Slabs' prescaled gradients (half floats) turned into normals in place, FINISH_VOXELS at a time:
    each direction times min(1, |grad| x ``inv``), unit normals when ``inv`` is None."""
    step = max(1, FINISH_VOXELS // max(1, out[0, ..., 0].size))
    for z in range(0, out.shape[0], step):
        part = out[z : z + step]
        v = part.astype(np.float32)
        _finish(v, np.sqrt(np.einsum("...i,...i->...", v, v)), None, None, 1.0, inv, part)


def _filter_slab(filt, density, image, a, b, progress):
    """The gradient image of slices ``a:b`` of ``density``, placed where they lie in ``image``."""
    sitk = itk()
    dimg = sitk.GetImageFromArray(density[a:b])
    dimg.SetSpacing(image.GetSpacing())
    dimg.SetDirection(image.GetDirection())
    dimg.SetOrigin(image.TransformIndexToPhysicalPoint((0, 0, a)))
    try:
        grad_img = filt.Execute(dimg)
    except RuntimeError:
        progress.check()
        raise
    progress.check()
    return grad_img


def _gradient_filter(image, sigma_mm):
    """The recursive Gaussian gradient filter, and the signed permutation ``(order, signs)`` that turns its
    index-axis components into LPS ones (None: the filter applies an oblique direction itself)."""
    sitk = itk()
    filt = sitk.GradientRecursiveGaussianImageFilter()
    filt.SetSigma(sigma_mm)
    filt.SetNormalizeAcrossScale(False)
    d = np.array(image.GetDirection(), dtype=np.float64).reshape(3, 3)
    ones = np.ones(3)
    if (
        np.array_equal(np.abs(d), np.abs(d).round())
        and np.array_equal(np.abs(d).sum(0), ones)
        and np.array_equal(np.abs(d).sum(1), ones)
    ):
        # axis-aligned (nearly every scan): index components, permuted and signed while finishing, the same
        # numbers as the filter's own direction step, without its pass over the image
        filt.SetUseImageDirection(False)
        order = np.argmax(np.abs(d), axis=1)  # LPS axis i is index axis order[i]
        return filt, (order, d[np.arange(3), order].astype(np.float32))
    filt.SetUseImageDirection(True)  # components along LPS axes, not index axes
    return filt, None


def _scale(picked):
    """The 99.5th percentile of the sampled magnitudes (1 when there are none or all are 0)."""
    sample = np.concatenate(picked) if picked else np.zeros(0, np.float32)
    g99 = float(np.percentile(sample, 99.5)) if sample.size else 0.0
    return np.float32(g99 if g99 > 0 else 1.0)


def _finish(vec, mag, act, axes, sign, inv_scale, out):
    """``out`` (half floats or float32) = ``vec`` (float32 [z, y, x, 3], its components reordered and signed
    by ``axes``) times ``sign`` / ``mag`` (``sign`` when ``mag`` is None; 0 where ``mag`` is 0 or outside
    ``act``), the factor at most ``inv_scale`` in size, a step of FINISH_VOXELS at a time."""
    step = max(1, FINISH_VOXELS // max(1, vec[0, ..., 0].size))
    order, signs = axes if axes is not None else (range(3), (1.0, 1.0, 1.0))
    for z in range(0, vec.shape[0], step):
        v = vec[z : z + step]
        if mag is None:
            inv = np.full(v.shape[:-1], np.float32(sign), np.float32)
        else:
            m = mag[z : z + step]
            inv = np.zeros(m.shape, np.float32)
            np.divide(np.float32(sign), m, out=inv, where=m > 0)
        if inv_scale is not None:
            np.minimum(inv, inv_scale, out=inv) if sign > 0 else np.maximum(inv, -inv_scale, out=inv)
        if act is not None:
            np.multiply(inv, act[z : z + step], out=inv)
        neg = np.negative(inv) if min(signs) < 0 else inv  # inv: never read when no sign is negative
        res = np.empty(v.shape, np.float32) if out.dtype == np.float16 else out[z : z + step]
        for i in range(3):  # component i (LPS): the filter's component order[i], signed
            np.multiply(v[..., order[i]], inv if signs[i] > 0 else neg, out=res[..., i])
        if out.dtype == np.float16:
            to_half(res, out[z : z + step])
