# SPDX-License-Identifier: GPL-3.0-or-later
"""The legibility measures of bench/bench_legibility.py on images whose answer is known."""

from __future__ import annotations

import importlib.util
import os

import numpy as np
from support.paths import ROOT

_spec = importlib.util.spec_from_file_location("bench_legibility", os.path.join(ROOT, "bench", "bench_legibility.py"))
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def _linear(lstar: float) -> float:
    """The grey (scene-linear) of a CIE L*."""
    return ((lstar + 16.0) / 116.0) ** 3


def test_toon_gap_of_three_known_tones():
    img = np.zeros((30, 90, 4))
    for k, lstar in enumerate((30.0, 55.0, 85.0)):
        img[:, 30 * k : 30 * (k + 1), :3] = _linear(lstar)
    img[..., 3] = 1.0
    assert abs(bench.toon_gap({"focus": img}, 3) - 25.0) < 0.5


def test_contour_width_and_darkness_of_a_drawn_ring():
    size, r = 101, 40.0
    y, x = np.mgrid[:size, :size]
    dist = np.hypot(x - 50, y - 50)
    disk = dist <= r
    plain = np.zeros((size, size, 4))
    plain[disk] = (0.8, 0.8, 0.8, 1.0)
    lined = plain.copy()
    lined[disk & (dist > r - 2.0)] = (0.2, 0.2, 0.2, 1.0)  # a 2 px line, 4x darker
    width, darkness = bench.contour_figures({"focus": lined}, {"focus": plain})
    assert abs(width - 2.0) < 0.5 and abs(darkness - 4.0) < 0.01
