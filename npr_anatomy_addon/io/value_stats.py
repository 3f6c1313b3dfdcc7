# SPDX-License-Identifier: GPL-3.0-or-later
"""A scan's intensity statistics: percentiles of a stride sample of its values (at most ``SAMPLE``).

The percentiles are numpy's (``np.percentile``, linear interpolation), the same numbers. A scan of small
integers (8 or 16 bits: nearly every CT and MRI) has its sample's values counted once, and every percentile
is then read off the counts: one pass over the sample instead of a partial sort of a copy of it for each
use (the Hounsfield check and the intensity window). Written by hand because numpy has no percentile of a
histogram; the interpolation below is numpy's own formula (``numpy.lib.function_base._lerp``), step by step,
so that the results are bit-identical to sorting (tested against ``np.percentile``).
"""

from __future__ import annotations

import numpy as np

SAMPLE = 4_000_000  # values the statistics are taken from: a deterministic stride keeps 512^3 scans cheap
COUNT_CHUNK = 1 << 18  # values counted per step: their int64 copy stays in the processor's cache
TOP_PROBE = 1 << 16  # values of the stride sample a high percentile's bound is read off (``top_percentile``)


def sample(values: np.ndarray) -> np.ndarray:
    """Every k-th value of ``values`` in C order, at most about ``SAMPLE`` of them (a view, no copy)."""
    flat = values.reshape(-1)
    return flat[:: max(1, flat.size // SAMPLE)]


def countable(values: np.ndarray) -> bool:
    """Integers of at most 16 bits: few distinct values, counted instead of sorted."""
    return values.dtype.kind in "iu" and values.dtype.itemsize <= 2


class ValueStats:
    """Percentiles of a sample of a scan's values (:func:`sample`)."""

    def __init__(self, values: np.ndarray) -> None:
        self.sample = sample(values)
        self._counts: tuple | None = None  # (lowest value, counts from it on), counted at the first use

    def percentiles(self, q: list) -> np.ndarray:
        """``np.percentile(sample, q)`` as float64 (small integers interpolated as int32, the way the import
        always took them: no 16-bit overflow between two values far apart)."""
        if not countable(self.sample):
            wide = self.sample.astype(np.float64)
            return np.atleast_1d(np.percentile(wide, q, overwrite_input=True)).astype(np.float64)
        if self._counts is None:
            self._counts = counts(self.sample)
        low, counted = self._counts
        return counted_percentiles(low, counted, q)


def counts(values: np.ndarray) -> tuple:
    """``(low, counts)``: how many of ``values`` (small integers) equal ``low``, ``low + 1``, ... ``max``."""
    low, high = int(values.min()), int(values.max())
    out = np.zeros(high - low + 1, np.int64)
    for a in range(0, values.size, COUNT_CHUNK):
        part = values[a : a + COUNT_CHUNK].astype(np.intp)
        part -= low
        out += np.bincount(part, minlength=out.size)
    return low, out


def counted_percentiles(low: int, counted: np.ndarray, q: list) -> np.ndarray:
    """``np.percentile`` (linear) of the int32 values that ``counted`` counts from ``low`` on, for each of ``q``."""
    n = int(counted.sum())
    cumulative = np.cumsum(counted)
    virtual = np.asanyarray((n - 1) * np.true_divide(np.atleast_1d(np.asarray(q, np.float64)), 100))
    previous = np.floor(virtual)
    following = previous + 1
    previous[virtual >= n - 1], following[virtual >= n - 1] = -1, -1  # numpy: the last value
    previous[virtual < 0], following[virtual < 0] = 0, 0
    previous, following = previous.astype(np.intp), following.astype(np.intp)
    a, b = (_order_statistic(cumulative, low, n, k) for k in (previous, following))
    return _lerp(a, b, np.asanyarray(virtual - previous))


def _lerp(a: np.ndarray, b: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """numpy's linear interpolation between the order statistics ``a`` and ``b`` (``numpy.lib.function_base._lerp``)."""
    diff_b_a = np.subtract(b, a)
    lerp = np.asanyarray(np.add(a, diff_b_a * gamma))
    np.subtract(b, diff_b_a * (1 - gamma), out=lerp, where=gamma >= 0.5, casting="unsafe", dtype=type(lerp.dtype))
    return lerp


def top_percentile(values: np.ndarray, q: float) -> float:
    """``float(np.percentile(values, q))`` of a 1-d float array (``values`` unchanged), bit for bit, for a ``q``
    near 100: only the values above a bound read off a stride sample of them are partially sorted, not all of
    them (the import's gradient scale: its 99.5th percentile of millions of magnitudes). Any bound that
    leaves the two order statistics numpy interpolates between among the values above it gives numpy's
    number; one that does not (a sample unlike the whole) falls back to sorting all of them."""
    n = values.size
    virtual = np.asanyarray((n - 1) * np.true_divide(np.atleast_1d(np.float64(q)), 100))
    previous = np.floor(virtual)
    if n < TOP_PROBE or not 0.5 * (n - 1) <= virtual[0] < n - 1:  # small, low or at the end: numpy's own way
        return float(np.percentile(values, q))
    k = int(previous[0])
    probe = values[:: n // TOP_PROBE].copy()
    j = int((2.0 * k / (n - 1) - 1.0) * (probe.size - 1))  # twice as far from the top as the k-th value
    bound = np.partition(probe, j)[j]
    below, top = int(np.count_nonzero(values < bound)), values[values >= bound]
    if below > k or below + top.size < n:  # the bound too high, or NaNs (neither above nor below: numpy's NaN)
        return float(np.percentile(values, q))
    top.partition([k - below, k + 1 - below])
    a, b = top[k - below : k - below + 1], top[k + 1 - below : k + 2 - below]
    return float(_lerp(a, b, np.asanyarray(virtual - previous))[0])


def _order_statistic(cumulative: np.ndarray, low: int, n: int, k: np.ndarray) -> np.ndarray:
    """The k-th smallest counted values (int32; k = -1: the largest)."""
    k = np.where(k < 0, k + n, k)
    return (low + np.searchsorted(cumulative, k, side="right")).astype(np.int32)
