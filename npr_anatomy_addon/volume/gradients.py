# SPDX-License-Identifier: GPL-3.0-or-later
"""The normal grid of a density volume: -grad(density) (recursive Gaussian), a slab of slices at a time,
as half floats, its length the gradient magnitude normalised by its 99.5th percentile (``normalise``
explains the grids). Pure numpy/SimpleITK, no Blender."""

from __future__ import annotations

from concurrent.futures import wait
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ..io.headers import itk
from ..io.import_settings import ImportSettings
from ..io.value_stats import top_percentile
from .half_floats import to_half
from .steps import in_background, in_blocks

if TYPE_CHECKING:  # for the annotation only: normalise imports this module
    from .normalise import Progress

# Gradients are computed a slab of z slices at a time (the recursive Gaussian's support is a few sigmas:
# each slab is padded by HALO_SIGMAS sigmas, which reproduces the whole-volume filter to well within
# half-float precision, see tests) so that no full-size float32 vector temporaries exist: the result is
# a half-float array, 6 bytes per voxel instead of the 12 + 12 + 8 of whole-volume filtering.
# The filter's own buffers cost ~40 bytes per slab voxel: 8M voxels keeps them near 0.35 GB (512^3: 15.6 B/voxel
# peak, bench_import) at ~15% more filtering than 16M slabs (17.4 B/voxel).
# A scan of one slab (most scans) gets its normals finished from the filter's output in the same pass; a
# bigger one keeps the prescaled gradient as half floats until the percentile over all slabs is known, and the
# .vdb writer finishes them as it builds the normal grid (no pass over them of their own). Only the tissue's
# box and a halo around it are filtered (the air beyond is 0 in every grid).
SLAB_VOXELS = 8 << 20  # voxels per slab, halo included (a small scan is one slab)
HALO_SIGMAS = 6.0
PERCENTILE_SAMPLE = 4_000_000  # at most this many active magnitudes for the gradient scale's percentile
FINISH_VOXELS = 1 << 20  # voxels per step when turning gradients into normals (bounds the temporaries)


def normals(
    density: np.ndarray,
    image: Any,
    settings: ImportSettings,
    active: np.ndarray,
    box: tuple,
    progress: Progress,
    clip: bool = True,
    beside: Callable[[], object] | None = None,
    zeros: Callable | None = None,
) -> tuple:
    """The normal grid of ``density``: -grad(density) in LPS components, 0 outside ``active``, its
    direction times min(1, |grad| / scale) with scale the 99.5th percentile of |grad| over a sample of the
    active voxels (every k-th in C order, at most PERCENTILE_SAMPLE): ``(normal, scale, factor)``. A scan of
    one slab: float32 normals (the .vdb save rounds them to half floats, once), factor None. Several slabs:
    -grad times a power of two as half floats, and the ``factor`` that the grid's writer finishes them with
    (``vdb_grids.finished_normals``, while it builds the grid: no pass of their own; the scale is known only
    once every slab is filtered). Without ``clip``, unit normals (scale 1). Only ``box`` (ITK index (x, y, z) min/max
    of ``active``) and a halo are filtered: beyond, all is 0. ``beside()``: run while one slab is filtered. ``zeros``:
    where the normals go (``compute_grids``'s; None: ``np.zeros``, or for one slab the filter's own output)."""
    spacing = image.GetSpacing()
    sigma_mm = float(settings.smoothing) * min(spacing)
    halo = [int(np.ceil(HALO_SIGMAS * sigma_mm / s)) + 1 for s in spacing[::-1]]  # z, y, x
    z_lo, z_hi, yx, crop = _region(density.shape, box, halo)
    inner = tuple(slice(s.start - c.start, s.stop - c.start) for s, c in zip(yx, crop))  # the box in the crop
    slice_voxels = max(1, (crop[0].stop - crop[0].start) * (crop[1].stop - crop[1].start))
    one = (min(density.shape[0], z_hi + halo[0]) - max(0, z_lo - halo[0])) * slice_voxels <= SLAB_VOXELS
    core = z_hi - z_lo if one else max(8, SLAB_VOXELS // slice_voxels - 2 * halo[0])
    # |grad| <= ~2 / spacing: a power of two keeps the half floats of a slab far inside half range and tiny
    # gradients out of its subnormals until they are finished
    prescale = np.float32(2.0 ** np.floor(np.log2(8192.0 * min(spacing))))
    out = None if one else (zeros or np.zeros)(density.shape + (3,), np.float16)  # untouched beyond the box
    every, seen, picked = max(1, int(np.count_nonzero(active)) // PERCENTILE_SAMPLE), 0, []
    filt, axes = _gradient_filter(image, sigma_mm)
    if one:
        progress.watch_filter(filt)  # one slab: the filter's own progress, and cancelling aborts it
    for z0 in range(z_lo, z_hi, core):
        z1 = min(z_hi, z0 + core)
        a, b = max(0, z0 - halo[0]), min(density.shape[0], z1 + halo[0])
        region = (slice(a, b), *crop)
        whole = one and _covers(density.shape, region)
        grad_img, dens_img = _filter_slab(filt, density, image, region, progress, beside if one else None, whole)
        parts = (slice(z0, z1), *yx), (slice(z0 - a, z1 - a), *inner)  # the box's part: in the scan, the output
        out, grad, act, part, lengths = _slab_arrays(grad_img, dens_img, out, active, *parts, whole, zeros)
        if clip:  # the magnitudes of the sampled active voxels (all of them lie in the box)
            m = lengths[act]
            picked.append(m[(-seen) % every :: every])
            seen, m = seen + m.size, None
        if one:  # one slab: finished here
            scale = _scale(picked) if clip else np.float32(1.0)
            _finish(grad, lengths, act, axes, -1.0, np.float32(1.0 / scale) if clip else None, part)
            return out, float(scale), None
        # -grad * prescale, finished by the writer; unit normals need no scale: finished now
        _finish(grad, None if clip else lengths, act, axes, -prescale if clip else -1.0, None, part)
        del grad, lengths, grad_img
        progress.update((z1 - z_lo) / (z_hi - z_lo))
    if not clip:
        return out, 1.0, None
    scale = _scale(picked)
    return out, float(scale), float(np.float32(1.0 / (scale * prescale)))


def _slab_arrays(grad_img, dens_img, out, active, box: tuple, inner: tuple, whole: bool, zeros=None) -> tuple:
    """``(out, grad, act, part, lengths)`` of a filtered slab (its gradient image and the filter's input image):
    the normal array (``out``: that of the slabs before, None: a scan of one slab), the slab's gradients
    over the tissue box's part of it (float32 [z, y, x, 3], components along the index axes, which
    ``_gradient_filter``'s ``axes`` turn into LPS ones while finishing), their voxels of ``active``, their part
    of ``out`` and their lengths. ``box``: the box's part as slices of the scan, ``inner``: of the filter's
    output. ``whole``: the filter's output covers the scan (one slab): its buffer becomes the normals and its
    input's the lengths (no arrays of their own: less memory, none of it new to the process), unless
    ``zeros`` (``normals``'s) gives the one-slab normals' array (a UI's: the memory its writer reads)."""
    if whole:
        grad = writable_array(grad_img)  # finished in place (or into ``zeros``'): 0 beyond ``active``
        out = grad if zeros is None else zeros(grad.shape, np.float32)
        return out, grad, active, out, _lengths(grad, writable_array(dens_img))
    grad = itk().GetArrayViewFromImage(grad_img)[inner]  # a view of the filter's buffer (no copy)
    out = (zeros or np.zeros)(active.shape + (3,), np.float32) if out is None else out  # one slab: float32
    return out, grad, active[box], out[box], _lengths(grad)


def _lengths(vec: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """|v| of float32 [z, y, x, 3] vectors (the root of the float32 sum of squares), a block of slices per core,
    into ``out`` (float32 [z, y, x]; None: a new array)."""
    out = np.empty(vec.shape[:-1], np.float32) if out is None else out

    def block(a, b):
        np.einsum("...i,...i->...", vec[a:b], vec[a:b], out=out[a:b])
        np.sqrt(out[a:b], out=out[a:b])  # while the block is in the cache

    in_blocks(block, len(vec), vec[0, ..., 0].size)
    return out


def _region(shape: tuple, box: tuple, halo: list) -> tuple:
    """``box`` (ITK index (x, y, z) min/max) in numpy order: ``(z_lo, z_hi, yx, crop)``, its slices z_lo:z_hi,
    its y and x slices ``yx``, and the y and x slices filtered, ``crop``: with ``halo`` (z, y, x) voxels
    around the box, within the scan."""
    (z_lo, y0, x0), (z_hi, y1, x1) = box[0][::-1], [h + 1 for h in box[1][::-1]]
    crop = tuple(slice(max(0, a - h), min(n, b + h)) for a, b, h, n in zip((y0, x0), (y1, x1), halo[1:], shape[1:]))
    return z_lo, z_hi, (slice(y0, y1), slice(x0, x1)), crop


def _covers(shape: tuple, region: tuple) -> bool:
    """Whether ``region`` (slices z, y, x) is the whole of an array of ``shape``."""
    return all((r.start, r.stop) == (0, n) for r, n in zip(region, shape))


def writable_array(image: Any) -> np.ndarray:
    """A numpy array over a SimpleITK image's own pixel buffer that may be written to (the array keeps the
    image alive). SimpleITK's view is read-only because copies of an image share its buffer until one is
    changed; the filter's output and input images here have no copies (``GetArrayViewFromImage`` makes the
    buffer the image's alone), so writing to it changes nothing else. Written by hand: SimpleITK has no
    writable view, and its copy (``GetArrayFromImage``) is the new memory this saves."""
    return np.asarray(_Buffer(image))


class _Buffer:
    """What numpy needs to view ``image``'s buffer (``__array_interface__``, writable), holding the image."""

    def __init__(self, image: Any) -> None:
        view = itk().GetArrayViewFromImage(image)
        self.image = image
        self.__array_interface__ = dict(view.__array_interface__, data=(view.__array_interface__["data"][0], False))


def _filter_slab(filt, density, image, region, progress, beside=None, keep=False):
    """The gradient image of ``density[region]`` (slices z, y, x), placed where it lies in ``image``, and with
    ``keep`` the filter's input image (a float32 copy of ``density[region]``, free once filtered; else None,
    its memory gone); with ``beside``, the filter runs on another thread (SimpleITK lets go of the GIL) while
    ``beside()`` runs here."""
    sitk = itk()
    dimg = sitk.GetImageFromArray(density[region])  # a copy: ``density`` is free from here on
    dimg.SetSpacing(image.GetSpacing())
    dimg.SetDirection(image.GetDirection())
    dimg.SetOrigin(image.TransformIndexToPhysicalPoint(tuple(r.start for r in region[::-1])))
    try:
        if beside is None:
            grad_img = filt.Execute(dimg)
        else:
            job = in_background(filt.Execute, dimg)
            try:
                beside()
            except BaseException:
                filt.Abort()
                wait([job])  # its own error (aborted) is not the one to report
                raise
            grad_img = job.result()
    except RuntimeError:
        progress.check()
        raise
    progress.check()
    return grad_img, dimg if keep else None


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
    sample = picked[0] if len(picked) == 1 else np.concatenate(picked) if picked else np.zeros(0, np.float32)
    g99 = top_percentile(sample, 99.5) if sample.size else 0.0  # np.percentile's number
    return np.float32(g99 if g99 > 0 else 1.0)


def _finish(vec, lengths, act, axes, sign, inv_scale, out):
    """``out`` (half floats or float32) = ``vec`` (float32 [z, y, x, 3], its components reordered and signed
    by ``axes``) times ``sign`` / |vec| (|vec|: ``lengths``; ``sign`` alone when ``lengths`` is
    None; 0 where |vec| is 0 or outside ``act``), the factor at most ``inv_scale`` in size, a step of
    FINISH_VOXELS at a time, the steps shared among the processor's cores (numpy lets go of the GIL in them)."""
    order, signs = axes if axes is not None else (range(3), (1.0, 1.0, 1.0))

    def finish_step(z, z1):
        step = z1 - z
        v = vec[z : z + step]
        if lengths is None:
            inv = np.full(v.shape[:-1], np.float32(sign), np.float32)
        else:
            m = lengths[z : z + step]
            inv = np.zeros(m.shape, np.float32)
            np.divide(np.float32(sign), m, out=inv, where=m > 0)
        if inv_scale is not None:
            np.minimum(inv, inv_scale, out=inv) if sign > 0 else np.maximum(inv, -inv_scale, out=inv)
        if act is not None:
            np.multiply(inv, act[z : z + step], out=inv)
        neg = np.negative(inv) if min(signs) < 0 else inv  # inv: never read when no sign is negative
        res = np.empty(v.shape, np.float32) if out.dtype == np.float16 else out[z : z + step]
        if tuple(order) != (0, 1, 2) and np.may_share_memory(v, res):  # in place, components reordered
            v = v.copy()
        for i in range(3):  # component i (LPS): the filter's component order[i], signed
            np.multiply(v[..., order[i]], inv if signs[i] > 0 else neg, out=res[..., i])
        if out.dtype == np.float16:
            to_half(res, out[z : z + step])

    in_blocks(finish_step, vec.shape[0], vec[0, ..., 0].size, FINISH_VOXELS)
