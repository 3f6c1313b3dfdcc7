# SPDX-License-Identifier: GPL-3.0-or-later
"""3D abstraction filters: the fast Kuwahara matches the slow reference; edges kept or blurred."""

from __future__ import annotations

import numpy as np

from npr_anatomy_addon.volume import filters3d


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
    for name, out in (("kuwahara", filters3d.kuwahara(vol, 2)), ("bilateral", filters3d.bilateral(vol, 2.0, 0.1))):
        assert _edge_width(out) <= 1, name
        assert out[2:-2, 2:-2, 2:8].std() < 0.6 * noise, f"{name} smooths flat regions"
    blurred = filters3d.box(vol, 2)
    assert _edge_width(blurred) >= 3
    assert blurred[2:-2, 2:-2, 2:8].std() < 0.5 * noise


# --- wired into the import and the levels ---------------------------------------------------


def test_import_filter_writes_extra_grids(tmp_path):
    from support.phantom import write_phantom

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.readers import read_scan
    from npr_anatomy_addon.volume import normalise as volume

    scan = read_scan(write_phantom(tmp_path / "ph.mha"))
    plain = volume.compute_grids(scan, ImportSettings())
    assert plain.density_filtered is None and plain.normal_filtered is None
    for method in ("BOX", "KUWAHARA", "BILATERAL"):
        g = volume.compute_grids(scan, ImportSettings(filter=method, filter_radius=2, filter_normals=False))
        assert g.normal_filtered is None
        expect = np.clip(filters3d.apply(g.density, method, 2), 0, 1)
        expect[g.density == 0] = 0  # air stays inactive
        assert np.allclose(g.density_filtered, expect, atol=1e-6)
        assert np.array_equal(g.density, plain.density)  # the raw grid is untouched
    g = volume.compute_grids(scan, ImportSettings(filter="BOX", filter_radius=3))
    # normals of the filtered field: outward (towards air) on the bone sphere's shell, unit length
    z, y, x = 32, 32, 33 + 24  # on the bone sphere's +x surface
    n = g.normal_filtered[z, y, x]
    assert abs(np.linalg.norm(n) - 1) < 1e-3
    assert abs(abs(n[0]) - 1) < 0.05  # along x (LPS components; sign depends on the axis convention)
    assert np.sign(n[0]) == np.sign(g.normal[z, y, x][0])


def test_level_uses_filtered_density_only_where_asked(fresh, tmp_path):
    """Skin level filtered: the soft-tissue sphere (skin only) changes much more than the bone
    sphere's interior; turning it off again gives exactly the unfiltered image."""
    import bpy
    from PIL import Image
    from support.phantom import write_phantom

    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.look.model import Look
    from npr_anatomy_addon.render import engine as render_mod
    from npr_anatomy_addon.scene import camera as camera_mod
    from npr_anatomy_addon.scene import scan_object
    from npr_anatomy_addon.volume import pipeline

    prep = pipeline.prepare_volume(
        write_phantom(tmp_path / "ph.mha"), ImportSettings(filter="BOX", filter_radius=3), str(tmp_path / "c")
    )
    assert prep.meta["filtered_grids"] == ["density_filtered", "normal_filtered"]
    look = Look()
    look.render.quality = "DRAFT"
    look.transfer_function.skin.opacity = 0.3
    obj = scan_object.create_scan_object(prep, look=look)
    assert {"density_filtered", "normal_filtered"} <= {g.name for g in obj.data.grids}
    sc = bpy.context.scene
    sc.render.resolution_x, sc.render.resolution_y = 96, 48
    render_mod.configure_render(sc, obj, "DRAFT")
    camera_mod.frame_camera(sc, obj)

    def render(name):
        render_mod.render_to_file(sc, str(tmp_path / name))
        return np.asarray(Image.open(tmp_path / name)).astype(int)

    base = render("base.png")
    look.levels[1].filtered = True
    scan_object.apply_look(obj, look)
    smooth = render("smooth.png")
    look.levels[1].filtered = False
    scan_object.apply_look(obj, look)
    assert np.array_equal(render("again.png"), base)
    diff = np.abs(smooth - base).max(axis=2)
    yy, xx = np.indices(diff.shape)

    def disk(half):
        ys, xs = np.nonzero(base[:, half, 3] > 128)
        cy, cx = ys.mean(), xs.mean() + half.start
        r = np.sqrt((ys - ys.mean()) ** 2 + (xs - xs.mean()) ** 2).max()
        return ((yy - cy) ** 2 + (xx - cx) ** 2) < (0.6 * r) ** 2

    left, right = disk(slice(0, 48)), disk(slice(48, 96))
    # which disk is bone: the one whose pixels are the bone colour (whiter)
    bone, soft = (left, right) if base[left][:, :3].mean() > base[right][:, :3].mean() else (right, left)
    assert diff[soft].mean() > 3 * diff[bone].mean() and diff[soft].mean() > 8
