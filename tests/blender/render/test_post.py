# SPDX-License-Identifier: GPL-3.0-or-later
"""The image-space (compositor) stack: each effect changes the image the way it claims, per level
where asked, in Cycles and EEVEE, from configs and scripts; off, it leaves no trace."""

from __future__ import annotations

import copy

import bpy
import numpy as np
import pytest
from PIL import Image
from support.phantom import write_phantom
from support.scene import no_post_effects

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look import illustration
from npr_anatomy_addon.look.model import LookError
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume import pipeline

W, H = 128, 64


@pytest.fixture
def phantom(fresh, tmp_path):
    prep = pipeline.prepare_volume(write_phantom(tmp_path / "ph.mha"), ImportSettings(), str(tmp_path / "c"))
    ill = illustration.Illustration(prep.meta["source"])
    ill.look.render.quality = "DRAFT"
    ill.look.transfer_function.skin.opacity = 0.3
    ill.output.size = [W, H]
    # the scan's box framed (fill 0), as these thresholds were measured: the spheres about 40 px across
    ill.camera.fill = 0.0
    obj = scan_object.create_scan_object(prep, look=ill.look)
    n = [0]

    def render(ill_):
        n[0] += 1
        path = tmp_path / f"r{n[0]}.png"
        render_mod.render_illustration(bpy.context.scene, obj, ill_, path)
        return np.asarray(Image.open(path).convert("RGBA")).astype(int)

    return ill, render


def _disks(img):
    """(bone, soft) masks of the two spheres' disks and their centres/radii, from an image."""
    yy, xx = np.indices(img.shape[:2])
    out = []
    for half in (slice(0, W // 2), slice(W // 2, W)):
        ys, xs = np.nonzero(img[:, half, 3] > 128)
        cy, cx = ys.mean(), xs.mean() + half.start
        r = np.sqrt((ys - ys.mean()) ** 2 + (xs - xs.mean()) ** 2).max()
        out.append((np.hypot(yy - cy, xx - cx), r))
    (d0, r0), (d1, r1) = out
    left_white = img[d0 < 0.6 * r0][:, :3].mean() > img[d1 < 0.6 * r1][:, :3].mean()
    return (out[0], out[1]) if left_white else (out[1], out[0])


def _ring_coverage(red, d, r, width=2.5, bins=48):
    """Fraction of directions around a disk in which a red pixel lies within ``width`` of its rim."""
    yy, xx = np.indices(red.shape)
    near = np.abs(d - r) <= width
    cy = (yy * (d < r)).sum() / max((d < r).sum(), 1)
    cx = (xx * (d < r)).sum() / max((d < r).sum(), 1)
    ang = ((np.arctan2(yy - cy, xx - cx) + np.pi) / (2 * np.pi) * bins).astype(int) % bins
    hit = np.zeros(bins, bool)
    hit[np.unique(ang[near & red])] = True
    present = np.zeros(bins, bool)
    present[np.unique(ang[near])] = True
    return hit[present].mean()


def _red(img):
    return (img[..., 0] > 180) & (img[..., 1] < 80) & (img[..., 2] < 80) & (img[..., 3] > 180)


def test_sobel_of_the_focus_mask_outlines_only_the_bone(phantom):
    ill, render = phantom
    base = render(ill)
    (bone_d, bone_r), (soft_d, soft_r) = _disks(base)
    e = ill.look.post.edges
    e.method, e.source, e.color, e.threshold = "SOBEL", "FOCUS_MASK", (1.0, 0.0, 0.0), 0.2
    img = render(ill)
    red = _red(img)
    assert _ring_coverage(red, bone_d, bone_r) > 0.95  # a line of the set colour along the silhouette
    assert not red[bone_d < 0.7 * bone_r].any()  # not inside the bone
    assert not red[soft_d < 1.3 * soft_r].any()  # and not around the soft tissue (only skin)
    inside = bone_d < 0.7 * bone_r
    assert np.abs(img[inside] - base[inside]).max() <= 2  # the rest of the image is untouched


def test_edges_on_depth_and_image_mark_both_silhouettes(phantom):
    ill, render = phantom
    base = render(ill)
    (bone_d, bone_r), (soft_d, soft_r) = _disks(base)
    for method, source, thr in (
        ("SOBEL", "DEPTH", 0.2),
        ("DOG", "DEPTH", 0.1),
        ("PREWITT", "IMAGE", 0.35),
        ("SOBEL", "NORMAL", 0.3),
    ):
        look = copy.deepcopy(ill)
        e = look.look.post.edges
        e.method, e.source, e.color, e.threshold, e.width = method, source, (1.0, 0.0, 0.0), thr, 1.0
        red = _red(render(look))
        for d, r in ((bone_d, bone_r), (soft_d, soft_r)):
            assert _ring_coverage(red, d, r) > 0.8, (method, source)
            assert red[d < 0.5 * r].mean() < 0.05, (method, source)


def _local_variance(lum, mask):
    pad = np.pad(lum, 1, mode="edge")
    stack = np.stack([pad[dy : dy + lum.shape[0], dx : dx + lum.shape[1]] for dy in range(3) for dx in range(3)])
    return stack.var(axis=0)[mask].mean()


def _edge_width(alpha_row):
    """Pixels over which a 0..255 alpha profile rises from 10% to 90% (first rising edge)."""
    a = alpha_row / 255.0
    lo = np.argmax(a > 0.1)
    hi = np.argmax(a > 0.9)
    return hi - lo


def test_kuwahara_flattens_inside_and_keeps_the_silhouette(phantom):
    ill, render = phantom
    ill.look.render.quality = "DRAFT"
    ill.look.levels[0].shading = "HATCHING"  # a textured inside to flatten
    base = render(ill)
    (bone_d, bone_r), _ = _disks(base)
    a = ill.look.post.abstraction
    a.method, a.where, a.size = "KUWAHARA", "ALL", 4
    img = render(ill)
    inside = bone_d < 0.6 * bone_r
    lum = lambda im: im[..., :3].mean(axis=2)  # noqa: E731
    assert _local_variance(lum(img), inside) < 0.5 * _local_variance(lum(base), inside)
    y = int(round(np.mean(np.nonzero(inside)[0])))
    assert _edge_width(img[y, :, 3]) <= _edge_width(base[y, :, 3]) + 1  # sharp silhouette, measured across


def test_abstraction_on_the_context_only_leaves_the_bone(phantom):
    ill, render = phantom
    base = render(ill)
    (bone_d, bone_r), (soft_d, soft_r) = _disks(base)
    for method in ("KUWAHARA", "ANISOTROPIC_KUWAHARA", "BILATERAL"):
        look = copy.deepcopy(ill)
        a = look.look.post.abstraction
        a.method, a.where, a.size = method, "CONTEXT", 5
        img = render(look)
        bone_in, soft_in = bone_d < 0.6 * bone_r, soft_d < 0.9 * soft_r
        diff = np.abs(img - base).max(axis=2)
        assert diff[bone_in].mean() < 0.25 * max(diff[soft_in].mean(), 1e-6) or diff[bone_in].max() <= 3, method


def test_stack_off_leaves_no_trace(phantom):
    ill, render = phantom
    base = render(ill)
    ill.look.post.edges.method, ill.look.post.edges.source = "SOBEL", "FOCUS_MASK"
    render(ill)
    sc = bpy.context.scene
    assert [vl.name for vl in sc.view_layers] == ["ViewLayer", "NPR Focus Mask"]
    assert sc.compositing_node_group is not None
    ill.look.post.edges.method = "NONE"
    again = render(ill)
    assert [vl.name for vl in sc.view_layers] == ["ViewLayer"]
    assert no_post_effects(sc)  # (the alpha's denoiser may stay: it was there before the stack)
    assert np.array_equal(again, base)


def test_coloured_background_is_composited_under_the_stack(phantom):
    ill, render = phantom
    ill.output.background = (0.2, 0.4, 0.6)
    ill.look.post.abstraction.method, ill.look.post.abstraction.where = "KUWAHARA", "ALL"
    img = render(ill)
    assert np.abs(img[0, 0] - (124, 170, 203, 255)).max() <= 2


def test_eevee_renders_the_stack_too(phantom):
    ill, render = phantom
    ill.look.render.engine = "EEVEE"
    ill.output.size = [64, 32]
    global W, H
    W, H = 64, 32
    try:
        base = render(ill)
        (bone_d, bone_r), (soft_d, soft_r) = _disks(base)
        e = ill.look.post.edges
        e.method, e.source, e.color, e.threshold = "SOBEL", "FOCUS_MASK", (1.0, 0.0, 0.0), 0.2
        red = _red(render(ill))
        assert _ring_coverage(red, bone_d, bone_r) > 0.8
        assert not red[soft_d < 1.2 * soft_r].any()
    finally:
        W, H = 128, 64


def test_stack_in_config_files(tmp_path):
    ill = illustration.Illustration(str(tmp_path / "scan.mha"))
    ill.look.post.edges.method = "DOG"
    ill.look.post.abstraction.method = "BILATERAL"
    config.save(ill, tmp_path / "a.toml")
    text = (tmp_path / "a.toml").read_text()
    assert "[look.post.edges]" in text and 'method = "DOG"' in text
    assert config.load(tmp_path / "a.toml").look.post.edges.method == "DOG"
    (tmp_path / "b.toml").write_text(text.replace('method = "DOG"', 'method = "CANNY"'))
    with pytest.raises(LookError, match=r"look.post.edges.method: 'CANNY' is not one of"):
        config.load(tmp_path / "b.toml")
