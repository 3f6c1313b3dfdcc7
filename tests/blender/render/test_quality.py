# SPDX-License-Identifier: GPL-3.0-or-later
"""Render quality presets and denoising: what a user notices of them.

- The presets denoise the colour and, through the compositor, the alpha (translucent skin does not
  speckle: its local alpha variance falls to near the converged render's).
- Denoising keeps the drawing: contour lines keep their width and darkness, hatching strokes their
  contrast, on a crop of the CT head, compared with a converged render.
- Every preset keeps the user's Cycles device (no forced CPU).
"""

from __future__ import annotations

import os

import bpy
import numpy as np
import pytest
from PIL import Image
from support.paths import HEAD, ROOT

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look.model import QUALITIES, Look
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import compositor, scan_object
from npr_anatomy_addon.volume import pipeline

SIZE = 160
ZOOM = 1.8  # the skull fills the frame
# the converged render's samples (two renders of each); the line and hatching measures of a reference of
# two 24-sample renders are within 2% of those of two 48-sample renders (measured 2026-12-20: contour
# pixels 374 against 367, their luminance 0.334 both, the hatching's spread 0.188 both)
REFERENCE_SAMPLES = 48
LINES_REFERENCE_SAMPLES = 24


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    d = tmp_path_factory.mktemp("head")
    return pipeline.prepare_volume(HEAD, ImportSettings(orientation="LPI"), d / "cache")


class Head:
    def __init__(self, prepared, tmp_path, zoom=ZOOM):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = bpy.context.scene
        self.obj = scan_object.create_scan_object(prepared)
        self.scene.render.resolution_x = self.scene.render.resolution_y = SIZE
        camera_mod.frame_camera(self.scene, self.obj, "ANTERIOR", zoom=zoom)
        self.tmp, self.n = tmp_path, 0

    def render(self, look, quality="FINAL", samples=None, denoise=None, seed=0):
        """RGBA floats in [0, 1] (straight alpha, as the PNG holds them)."""
        scan_object.apply_look(self.obj, look)
        render_mod.configure_render(self.scene, self.obj, quality, "CYCLES", look)
        if samples is not None:
            self.scene.cycles.samples = samples
        if denoise is not None:
            render_mod.set_denoising(self.scene, denoise)
        self.scene.cycles.seed = seed
        compositor.setup_post(self.scene, look, "TRANSPARENT")
        self.n += 1
        path = self.tmp / f"q{self.n}.png"
        render_mod.render_to_file(self.scene, str(path))
        return np.asarray(Image.open(path).convert("RGBA"), dtype=np.float64) / 255.0


def _reference(h, look, samples=REFERENCE_SAMPLES):
    """The converged render: the mean of two renders of ``samples`` samples with different seeds."""
    return (
        h.render(look, samples=samples, denoise="", seed=1) + h.render(look, samples=samples, denoise="", seed=2)
    ) / 2


def _skin() -> Look:
    look = Look()
    look.transfer_function.skin.opacity = 0.08  # a thin translucent veil: where alpha speckles
    return look.validate()


def test_presets_denoise_the_alpha_so_translucent_skin_does_not_speckle(head, tmp_path):
    h = Head(head, tmp_path, zoom=1.0)
    look = _skin()
    ref = _reference(h, look)
    veil = (ref[..., 3] > 0.05) & (ref[..., 3] < 0.7)  # translucent pixels only
    assert veil.sum() > 500
    raw = h.render(look, samples=2, denoise="")
    clean = h.render(look, samples=2, denoise="HIGH")
    assert h.scene.compositing_node_group.nodes.get("NPR Denoise Alpha") is not None

    def speckle(img):
        """The alpha's pixel-to-pixel noise over the veil: the local variance (3x3 windows) of its
        deviation from the converged render (a smooth deviation, the denoiser's bias, is no speckle)."""
        e = img[..., 3] - ref[..., 3]
        pad = np.pad(e, 1, mode="edge")
        win = np.stack([pad[i : i + e.shape[0], j : j + e.shape[1]] for i in range(3) for j in range(3)])
        return float(win.var(axis=0)[veil].mean())

    # measured: 0.39x (what is left is mostly the veil's edges, a little softened, not speckle)
    assert speckle(clean) < 0.5 * speckle(raw), (speckle(clean), speckle(raw))


def _lines(img, covered):
    """Contour pixels: dark (straight-alpha luminance below 0.45, the darkest ~5% of the converged
    render's bone) and covered; their count and mean luminance."""
    lum = img[..., :3] @ np.array([0.2126, 0.7152, 0.0722])
    line = covered & (lum < 0.45) & (img[..., 3] > 0.5)
    return int(line.sum()), float(lum[line].mean()) if line.any() else 1.0


def test_denoising_keeps_contours_and_hatching(head, tmp_path):
    """On the face's crop: as many contour pixels, as dark, as in the converged render (within 15%),
    and hatching strokes as contrasted (the luminance spread over the bone within 15%)."""
    h = Head(head, tmp_path)
    lined = Look()
    lined.levels[0].contours.enabled = True
    lined.transfer_function.skin.opacity = 0.0
    lined.validate()
    ref = _reference(h, lined, LINES_REFERENCE_SAMPLES)
    crop = np.zeros(ref.shape[:2], bool)
    crop[SIZE // 5 : 4 * SIZE // 5, SIZE // 5 : 4 * SIZE // 5] = True
    covered = crop & (ref[..., 3] > 0.5)
    n_ref, dark_ref = _lines(ref, covered)
    assert n_ref > 100
    den = h.render(lined, "DRAFT")
    assert h.scene.cycles.use_denoising
    n, dark = _lines(den, covered)
    assert abs(n - n_ref) <= 0.15 * n_ref and abs(dark - dark_ref) <= 0.1 * dark_ref, (n, n_ref, dark, dark_ref)

    hatched = Look()
    hatched.levels[0].shading = "HATCHING"
    hatched.transfer_function.skin.opacity = 0.0
    hatched.validate()
    ref = _reference(h, hatched, LINES_REFERENCE_SAMPLES)
    bone = crop & (ref[..., 3] > 0.9)
    spread_ref = float(np.std(ref[..., :3][bone].mean(-1)))
    den = h.render(hatched, "DRAFT")
    spread = float(np.std(den[..., :3][bone].mean(-1)))
    assert spread_ref > 0.05 and abs(spread - spread_ref) <= 0.15 * spread_ref, (spread, spread_ref)


def test_presets_keep_the_users_cycles_device(fresh):
    sc = bpy.context.scene
    sc.cycles.device = "GPU"  # the user's choice (without a GPU Cycles falls back by itself)
    for q in QUALITIES:
        render_mod.configure_render(sc, None, q, "CYCLES")
        assert sc.cycles.device == "GPU"


def test_a_look_raises_its_own_sample_floor_and_fines_its_step(fresh):
    """Hatching doubles every preset's samples; the brain MRI look asks for 4x and the finest step
    (its thin gyri: bench/bench_quality.py), and at FINAL half a voxel's step, as the label look does
    (one-voxel steps draw its gyri and the labels' soft edges biased: docs/user/eevee.md); the default
    look takes the presets as they are. X-Toon doubles EEVEE's render samples alone (the depth it reads
    steps with the slices), not Cycles'."""
    sc = bpy.context.scene
    hatched, xtoon = Look(), Look()
    hatched.levels[0].shading, xtoon.levels[0].shading = "HATCHING", "XTOON"
    hatched.validate(), xtoon.validate()
    mri, labels = (
        config.load(os.path.join(ROOT, "sample_configs", name), need_scan=False).look
        for name in ("mri_brain_gyri.toml", "ct_labels_liver_focus.toml")
    )
    for q in QUALITIES:
        preset = render_mod.QUALITY[q]
        final = q == "FINAL"
        cases = (
            (Look().validate(), 1, preset["step"], 1),
            (hatched, 2, preset["step"], 2),
            (xtoon, 1, preset["step"], 2),
            (mri, 4, 0.5 if final else 1.0, 4),
            (labels, 2, 0.5 if final else preset["step"], 2),
        )
        for look, factor, step, eevee_factor in cases:
            render_mod.configure_render(sc, None, q, "CYCLES", look)
            assert sc.cycles.samples == factor * preset["samples"], (q, factor)
            assert sc.cycles.volume_step_rate == pytest.approx(step), q
            assert sc.eevee.taa_render_samples == eevee_factor * preset["eevee_taa"], (q, eevee_factor)


def test_preview_renders_a_share_of_the_pixels_into_a_full_size_png(head, tmp_path):
    """PREVIEW renders 0.65 of the width and height (42% of the pixels) and resamples the PNG to the
    size asked for: the same anatomy in the same place as a full-size render, and the scene's
    resolution as it was. Looks drawn in screen pixels, EEVEE and the other presets render it all."""
    default = Look().validate()
    assert render_mod.render_scale("PREVIEW", default) == pytest.approx(0.65)
    assert render_mod.render_scale("DRAFT", default) == render_mod.render_scale("FINAL", default) == 1.0
    assert render_mod.render_scale("PREVIEW", default, "EEVEE") == 1.0
    hatched, pixels = Look(), Look()
    hatched.levels[0].shading = "HATCHING"
    pixels.levels[0].contours.width_mode = "PIXELS"
    for look in (hatched.validate(), pixels.validate()):
        assert render_mod.render_scale("PREVIEW", look) == 1.0

    h = Head(head, tmp_path)
    scan_object.apply_look(h.obj, default)
    render_mod.configure_render(h.scene, h.obj, "PREVIEW", "CYCLES", default)
    alphas = []
    for scale in (1.0, render_mod.render_scale("PREVIEW", default)):
        path = tmp_path / f"preview_{scale}.png"
        render_mod.render_to_file(h.scene, str(path), scale=scale)
        with Image.open(path) as im:
            assert im.size == (SIZE, SIZE)
            alphas.append(np.asarray(im.convert("RGBA"), dtype=np.float64)[..., 3] / 255.0 > 0.5)
        assert h.scene.render.resolution_percentage == 100
    full, share = alphas
    iou = (full & share).sum() / (full | share).sum()
    assert full.sum() > 0.2 * SIZE * SIZE and iou > 0.95, iou
