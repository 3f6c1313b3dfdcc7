# SPDX-License-Identifier: GPL-3.0-or-later
"""The scan's percentiles read off its counted values are numpy's, bit for bit."""

from __future__ import annotations

import numpy as np
import SimpleITK as sitk
from support.paths import HEAD

from npr_anatomy_addon.io import value_stats
from npr_anatomy_addon.io.readers import read_scan
from npr_anatomy_addon.io.value_stats import ValueStats

QS = [0.0, 0.0001, 0.5, 1.0, 2.5, 33.3333, 50.0, 99.0, 99.5, 99.9999, 100.0]


def test_counted_percentiles_are_numpys():
    """Every small integer type, samples from 1 value to thousands, narrow and full ranges, every percentile
    the import uses and the ends: the same float64 numbers as np.percentile of the values as int32."""
    rng = np.random.default_rng(1)
    for dtype in (np.int8, np.uint8, np.int16, np.uint16):
        info = np.iinfo(dtype)
        for n in (1, 2, 3, 7, 100, 4099):
            for lo, hi in ((info.min, info.max), (0, 3), (-3 if info.min < 0 else 5, 40)):
                values = rng.integers(lo, hi + 1, size=n).astype(dtype)
                want = np.percentile(values.astype(np.int32), QS)
                got = ValueStats(values).percentiles(QS)
                assert got.dtype == np.float64 and np.array_equal(got, want), (dtype, n, lo, hi)


def test_float_scans_take_numpys_percentiles():
    values = np.random.default_rng(2).normal(0.0, 1.0, 5000).astype(np.float32)
    assert np.array_equal(
        ValueStats(values).percentiles([1.0, 99.5]), np.percentile(values.astype(np.float64), [1, 99.5])
    )


def test_the_head_counted_once(monkeypatch):
    """The bundled CT head (int16): the Hounsfield check and the intensity window read the same counts,
    and they give np.percentile's numbers over the scan's values."""
    calls = []
    real = value_stats.counts
    monkeypatch.setattr(value_stats, "counts", lambda values: calls.append(values.size) or real(values))
    scan = read_scan(HEAD)
    values = sitk.GetArrayViewFromImage(scan.image).astype(np.int32)
    assert np.array_equal(scan.percentiles([0.5, 99.5]), np.percentile(values, [0.5, 99.5]))
    assert calls == [values.size]  # once, by the Hounsfield check; the whole scan (under the sample's size)


def test_top_percentile_is_numpys():
    """The gradient scale's percentile, read off the values above a sampled bound: np.percentile's number bit
    for bit, for smooth, tied, constant, sorted (the stride sample unlike the whole: the bound falls back) and
    mostly-zero magnitudes, a NaN among them, sizes around the sample's, high and low percentiles; the values
    left as they were."""
    rng = np.random.default_rng(4)
    for n in (1, 3, value_stats.TOP_PROBE - 1, value_stats.TOP_PROBE + 1, 300_007):
        sorted_ = np.sort(rng.random(n).astype(np.float32))
        cases = [
            rng.exponential(size=n).astype(np.float32),
            rng.integers(0, 4, n).astype(np.float32),
            np.full(n, 0.25, np.float32),
            sorted_,
            sorted_[::-1].copy(),
            np.where(np.arange(n) % 50 == 0, rng.random(n), 0.0).astype(np.float32),
        ]
        with_nan = rng.random(n).astype(np.float32)
        with_nan[n // 2] = np.nan
        for values in [*cases, with_nan]:
            before = values.copy()
            for q in (99.5, 99.99, 99.0, 90.0, 50.0, 100.0, 0.0):
                want, got = float(np.percentile(values, q)), value_stats.top_percentile(values, q)
                assert want == got or (np.isnan(want) and np.isnan(got)), (n, q, want, got)
            assert np.array_equal(values, before, equal_nan=True)
    n = 16 * value_stats.TOP_PROBE  # every 16th value 10, the stride sample's every one: its bound above the 90th
    unlike = np.where(np.arange(n) % 16 == 0, 10.0, rng.random(n)).astype(np.float32)
    assert value_stats.top_percentile(unlike, 90.0) == float(np.percentile(unlike, 90.0)) < 1.0
