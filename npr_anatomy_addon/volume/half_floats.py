# SPDX-License-Identifier: GPL-3.0-or-later
"""float32 -> float16 conversion of large arrays, bit for bit what numpy's ``astype`` gives.

Written by hand because numpy 1.26 (Blender 5.0's) converts half floats one value at a time in a
scalar loop, slowest on the tiny values a gradient has in air (up to 60 ns a value: a third of an
import's time for its normal grid; the way back, half to float32, is fast in numpy). The
same rounding (to nearest, ties to even, subnormals included) done with whole-array integer and float
operations takes a few ns a value. Only finite values inside half range (|x| <= 65504) are converted
exactly like numpy; the grids never hold others (a normal is at most 1 long, a prescaled gradient far
inside the range).
"""

from __future__ import annotations

import numpy as np

CHUNK = 1 << 14  # values per step: the temporaries stay in the processor's cache (measured: 15% faster than 1 << 18)

_HALF_MIN_NORMAL_BITS = np.uint32(113 << 23)  # float32 bits of 2**-14, the smallest normal half
_DENORM_MAGIC = np.float32(0.5)  # adding it rounds a subnormal half's mantissa in place
_DENORM_MAGIC_BITS = np.uint32(0x3F000000)
_REBIAS_TO_HALF = np.uint32((((15 - 127) << 23) + 0xFFF) & 0xFFFFFFFF)  # exponent 127 -> 15, +half an ulp - 1


def to_half(values: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """float32 ``values`` as float16 (into ``out``, float16 of the same shape, when given)."""
    if out is not None and not out.flags.c_contiguous:  # a part of a bigger array: converted, then copied in
        out[...] = to_half(values)
        return out
    src = np.ascontiguousarray(values, dtype=np.float32).reshape(-1)
    if out is None:
        out = np.empty(np.shape(values), dtype=np.float16)
    dst = out.reshape(-1).view(np.uint16)
    for a in range(0, src.size, CHUNK):
        bits = src[a : a + CHUNK].view(np.uint32)
        mag = bits & np.uint32(0x7FFFFFFF)
        sign = (bits >> np.uint32(16)) & np.uint32(0x8000)
        # normal halves: rebias the exponent and round the 13 dropped mantissa bits to nearest even
        odd = (mag >> np.uint32(13)) & np.uint32(1)
        normal = (mag + _REBIAS_TO_HALF + odd) >> np.uint32(13)
        # subnormal halves: a float addition rounds the mantissa at the half's last place
        sub = (mag.view(np.float32) + _DENORM_MAGIC).view(np.uint32) - _DENORM_MAGIC_BITS
        half = np.where(mag < _HALF_MIN_NORMAL_BITS, sub, normal)
        half |= sign
        dst[a : a + CHUNK] = half
    return out
