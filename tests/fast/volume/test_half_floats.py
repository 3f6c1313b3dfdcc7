# SPDX-License-Identifier: GPL-3.0-or-later
"""The hand-written half-float conversion gives numpy's results bit for bit (every half value, ties,
subnormals, signed zeros); their speed is bench_import's."""

from __future__ import annotations

import numpy as np

from npr_anatomy_addon.volume.half_floats import to_half


def test_every_half_converts_to_itself():
    every = np.arange(1 << 16, dtype=np.uint32).astype(np.uint16).view(np.float16)
    every = every[np.isfinite(every)]
    assert np.array_equal(to_half(every.astype(np.float32)).view(np.uint16), every.view(np.uint16))


def test_float32_rounds_like_numpy_ties_and_subnormals_included():
    rng = np.random.default_rng(7)
    halves = np.arange(1 << 16, dtype=np.uint32).astype(np.uint16).view(np.float16)
    h32 = halves[np.isfinite(halves)].astype(np.float32).view(np.uint32).astype(np.int64)
    # every float32 next to a half, the exact midpoints (ties) between halves, and random values
    near = np.concatenate([h32 + d for d in (-1, 1, 1 << 12, (1 << 12) - 1, (1 << 12) + 1, -(1 << 12))])
    near = near[(near >= 0) & (near < 1 << 31)].astype(np.uint32).view(np.float32)
    values = np.concatenate(
        [
            near,
            -near,
            rng.uniform(-65504, 65504, 100_000).astype(np.float32),
            (rng.standard_normal(100_000) * 1e-5).astype(np.float32),
            np.float32([0.0, -0.0, 65504.0, -65504.0, 2.0**-25, 2.0**-24, 1e-40]),
        ]
    )
    values = values[np.abs(values) <= 65504]
    assert np.array_equal(to_half(values).view(np.uint16), values.astype(np.float16).view(np.uint16))


def test_into_an_existing_array_of_any_shape():
    v = np.random.default_rng(1).standard_normal((64, 128, 128, 3)).astype(np.float32)
    out = np.empty(v.shape, np.float16)
    assert to_half(v, out) is out and np.array_equal(out, v.astype(np.float16))
    part = np.zeros((64, 160, 160, 3), np.float16)
    inner = part[:, 10:138, 20:148]  # a box inside a bigger array (not contiguous)
    assert to_half(v, inner) is inner and np.array_equal(part[:, 10:138, 20:148], v.astype(np.float16))
    assert not part[:, :10].any() and not part[:, :, 148:].any()
