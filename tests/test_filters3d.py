# SPDX-License-Identifier: GPL-3.0-or-later
"""3D abstraction filters: the fast Kuwahara matches the slow reference; edges kept or blurred."""

from __future__ import annotations

import numpy as np

from npr_anatomy_addon import filters3d


def test_kuwahara_matches_reference_on_a_crop():
    rng = np.random.default_rng(3)
    vol = rng.random((9, 8, 7)).astype(np.float32)
    for r in (1, 2):
        fast = filters3d.kuwahara(vol, r)
        slow = filters3d.kuwahara_reference(vol, r)
        assert np.allclose(fast, slow, atol=1e-5), np.abs(fast - slow).max()


def _step(n=24):
    z, y, x = np.indices((n, n, n))
    rng = np.random.default_rng(5)
    vol = np.where(x < n // 2, 0.2, 0.8).astype(np.float32)
    return vol + rng.normal(0, 0.03, vol.shape).astype(np.float32)


def _edge_width(vol):
    """Voxels (along x, mid-plane) over which the profile climbs from 10% to 90% of the step."""
    profile = vol[:, :, :].mean(axis=(0, 1))
    lo, hi = profile[:4].mean(), profile[-4:].mean()
    t = (profile - lo) / (hi - lo)
    return int(np.sum((t > 0.1) & (t < 0.9)))


def test_kuwahara_and_bilateral_keep_a_step_box_blurs_it():
    vol = _step()
    noise = vol[:, :, :8].std()
    for name, out in (("kuwahara", filters3d.kuwahara(vol, 2)),
                      ("bilateral", filters3d.bilateral(vol, 2.0, 0.1))):
        assert _edge_width(out) <= 1, name
        assert out[2:-2, 2:-2, 2:8].std() < 0.6 * noise, f"{name} smooths flat regions"
    blurred = filters3d.box(vol, 2)
    assert _edge_width(blurred) >= 3
    assert blurred[2:-2, 2:-2, 2:8].std() < 0.5 * noise
