# SPDX-License-Identifier: GPL-3.0-or-later
"""The transfer-function plot: the function over the scan's histogram, as pixels (pure numpy), and
the panel's preview image of it."""

from __future__ import annotations

from typing import Any

import numpy as np

PLOT_SIZE = (256, 128)
_plot_key = [None]


def plot_pixels(look: Any, histogram: list, size: tuple = PLOT_SIZE) -> np.ndarray:
    """RGBA float image (rows bottom to top): histogram bars (grey, square-root scale), the
    transfer function's opacity as a filled curve in its colours, level thresholds as lines."""
    w, h = size
    img = np.empty((h, w, 4), np.float32)
    img[:] = (0.13, 0.13, 0.13, 1.0)
    ys = (np.arange(h)[:, None] + 0.5) / h
    hist = np.asarray(histogram or [0.0], np.float64)
    if hist.max() > 0:
        hist = np.sqrt(hist / hist.max())
    bins = np.minimum((np.arange(w) * len(hist)) // w, len(hist) - 1)
    img[ys <= hist[bins][None, :] * 0.95] = (0.32, 0.32, 0.32, 1.0)
    pts = look.transfer_function.points()
    xs = (np.arange(w) + 0.5) / w
    dens = [p.density for p in pts]
    opacity = np.interp(xs, dens, [p.opacity for p in pts])
    colour = np.stack([np.interp(xs, dens, [p.color[c] for p in pts]) for c in range(3)], axis=1)
    fill = ys <= opacity[None, :] * 0.95
    rgb = img[..., :3]
    mixed = rgb * 0.35 + colour[None, :, :] * 0.65
    rgb[fill] = mixed[fill]
    top = np.clip((opacity * 0.95 * h).astype(int), 0, h - 1)
    img[top, np.arange(w), :3] = np.minimum(colour * 1.2 + 0.15, 1.0)
    for lv in look.levels[:-1]:
        x = min(w - 1, int(lv.min_density * w))
        img[::2, x, :3] = (1.0, 1.0, 1.0)
    return img


def plot_preview(pcoll: Any, name: str, look: Any, histogram: list) -> Any:
    """The preview (icon) in ``pcoll`` showing ``look``'s transfer function; redrawn only when it
    changed. None without a preview collection (add-on not registered)."""
    if pcoll is None:
        return None
    preview = pcoll.get("tf_plot") or pcoll.new("tf_plot")
    key = (name, repr(look.transfer_function.points()), tuple(lv.min_density for lv in look.levels), len(histogram))
    if _plot_key[0] != key:
        preview.image_size = PLOT_SIZE
        preview.image_pixels_float.foreach_set(plot_pixels(look, histogram).ravel())
        _plot_key[0] = key
    return preview


def forget() -> None:
    _plot_key[0] = None
