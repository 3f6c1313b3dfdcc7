# SPDX-License-Identifier: GPL-3.0-or-later
"""Each NPR style does what it claims, measured on renders of a synthetic phantom (Cycles)."""

from __future__ import annotations

import math
import os

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector
from PIL import Image
from support.phantom import BONE_CENTRE, RADIUS, SOFT_CENTRE, TWO_SPHERES, write_phantom, write_two_spheres
from support.stage import (
    TOON_TONES,
    H,
    Stage,
    W,
    _spearman,
    base_look,
    contour_renders,
    hatch_measures,
    lum,
    srgb_to_linear,
    sun_look,
    toon_measures,
    warmth_across,
)

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look.model import Look, LookError
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from npr_anatomy_addon.volume.pipeline import prepare_volume


@pytest.fixture(scope="module")
def phantom(tmp_path_factory):
    d = tmp_path_factory.mktemp("phantom")
    return prepare_volume(write_phantom(d / "phantom.mha"), ImportSettings(), d / "cache")


def test_toon_has_at_most_n_plus_1_tones_in_nl_order(phantom, tmp_path):
    tone, nearest, rings = toon_measures(Stage(phantom, tmp_path))
    tones = TOON_TONES
    # band boundaries are antialiased by the pixel filter (1.5 px), so a few pixels sit between tones
    assert (nearest < 0.04).mean() > 0.85, f"only {(nearest < 0.04).mean():.1%} of pixels sit on a tone"
    # distinct tones: runs of adjacent 0.02-wide bins that each hold more than 3% of the pixels
    hist, _ = np.histogram(tone, bins=np.arange(0.0, 1.2, 0.02))
    above = np.concatenate([[0], (hist > 0.03 * tone.size).astype(int), [0]])
    clusters = int((np.diff(above) == 1).sum())
    assert 3 <= clusters <= 4, f"{clusters} tones, at most N+1 = 4"
    assert len({int(np.argmin(np.abs(tones - t))) for t in tone[nearest < 0.04]}) >= 3
    # n.l falls from the centre (facing the headlight) to the rim: tones must fall with it
    assert all(b <= a + 0.01 for a, b in zip(rings, rings[1:])), rings
    assert rings[0] > 0.95 and rings[-1] < 0.8


def test_contours_darken_the_silhouette(phantom, tmp_path):
    on, off, rim, core = contour_renders(Stage(phantom, tmp_path))
    assert rim.sum() > 50
    assert on[rim].mean() < 0.5 * off[rim].mean(), "contour line along the silhouette"
    assert off[rim].mean() > 0.8 * off[core].mean(), "no line when contours are off"
    assert np.abs(on[core] - off[core]).max() < 0.02, "the interior is untouched"


def test_ink_makes_the_lines_of_a_translucent_level_an_opaque_stroke(phantom, tmp_path):
    """On a translucent level (opacity 0.02) a contour is as faint as the tissue; with ink 1 its rim is
    at least twice as opaque and clearly darker over white, the sphere's middle as it was; the ink is a
    node value (no rebuild from 1 to 0.5) and ink 0 leaves the material without it."""
    st = Stage(phantom, tmp_path)
    middle, rim = st.glass_masks(0.5, (0.9, 1.0))

    def look(ink):
        lk = _glass()
        lk.render.denoise = False  # the middle is compared pixel for pixel
        ct = lk.levels[0].contours
        ct.enabled, ct.threshold, ct.strength, ct.color, ct.gradient_gate, ct.ink = True, 0.4, 1.0, (0, 0, 0), 0.05, ink
        return lk.validate()

    def over_white(px):
        a = px[..., 3].astype(float) / 255
        return lum(px) * a + (1 - a)

    faint, inked = st.render(look(0.0)), st.render(look(1.0))
    a_faint, a_inked = (px[..., 3][rim].astype(float).mean() / 255 for px in (faint, inked))
    assert a_inked > 2 * a_faint, (a_faint, a_inked)
    assert over_white(inked)[rim].mean() < over_white(faint)[rim].mean() - 0.15
    assert np.abs(faint[middle].astype(int) - inked[middle].astype(int)).max() <= 3, "the middle is untouched"
    tree = st.obj.data.materials[0].node_tree
    count = len(tree.nodes)
    scan_object.apply_look(st.obj, look(0.5))
    assert len(tree.nodes) == count and tree.nodes["NPR Level 0 Contour Ink"].outputs[0].default_value == 0.5
    scan_object.apply_look(st.obj, look(0.0))
    assert "NPR Level 0 Contour Ink" not in tree.nodes


def test_hatching_strokes_at_set_spacing_only_in_shadow(phantom, tmp_path):
    st = Stage(phantom, tmp_path)
    look, _ = sun_look(st, "HATCHING")
    look.levels[0].hatching.spacing = 8.0
    period, shadow, lit = hatch_measures(st, st.render(look.validate()))
    assert abs(period - 8.0) < 8.0 * 0.2, f"stroke period {period:.1f} px, set 8"
    assert shadow > 5 * lit, "no strokes where the light is bright"
    # EEVEE needs 1-2 px froxels for screen-space strokes: chosen automatically with hatching
    render_mod.configure_render(st.scene, st.obj, "FINAL", "EEVEE", look)
    assert st.scene.eevee.volumetric_tile_size == "1"
    render_mod.configure_render(st.scene, st.obj, "DRAFT", "EEVEE", look)
    assert st.scene.eevee.volumetric_tile_size in ("1", "2")


def test_two_tone_hue_moves_from_cool_to_warm_with_light(phantom, tmp_path):
    st = Stage(phantom, tmp_path)
    look, sun = sun_look(st, "TWO_TONE")
    look.levels[0].two_tone.specular = 0.0
    xs, warmth = warmth_across(st, st.render(look.validate()))
    assert _spearman(xs, warmth) < -0.9, "warm on the lit (left) side, cool on the far side"
    assert warmth[:5].mean() > 0.3 and warmth[-5:].mean() < -0.1
    # the light object drives the shading: turn it round and the warm side follows
    sun.rotation_euler = Vector((1.0, -0.3, 0.0)).to_track_quat("Z", "Y").to_euler()
    assert _spearman(*warmth_across(st, st.render(look))) > 0.9


def test_saturation_variation_divides_context_saturation(phantom, tmp_path):
    st = Stage(phantom, tmp_path)
    look = base_look()
    skin = look.levels[1]
    skin.shading = "NONE"
    skin.abstraction.saturation = False
    plain = st.render(look.validate())
    skin.abstraction.saturation, skin.abstraction.saturation_factor = True, 2.0
    faded = st.render(look.validate())
    disc, _ = st.mask(SOFT_CENTRE, 0.0, 0.97)
    disc &= plain[..., 3] > 20

    def saturation(px):
        lin = srgb_to_linear(px[..., :3])[disc]
        mx, mn = lin.max(axis=1), lin.min(axis=1)
        return ((mx - mn) / np.maximum(mx, 1e-6)).mean()

    ratio = saturation(plain) / saturation(faded)
    assert 1.7 < ratio < 2.3, f"saturation dropped by {ratio:.2f}, set 2"
    bone, _ = st.mask(BONE_CENTRE, 0.0, 0.8)
    assert np.abs(plain[bone].astype(int) - faded[bone].astype(int)).max() <= 4, "focus level untouched"


def test_depth_cueing_moves_the_far_sphere_towards_the_cue_colour(phantom, tmp_path):
    """Both spheres in one flat level, seen obliquely so one is nearer: with depth cueing towards black the
    far sphere's colour moves towards black much more than the near one's; the warm/cool shift makes the
    near sphere warmer (more red than blue) and the far one cooler, relative to the plain render."""
    st = Stage(phantom, tmp_path)
    camera_mod.frame_camera(st.scene, st.obj, "ANTERIOR", azimuth=30.0)
    bpy.context.view_layer.update()
    cam = st.camera.matrix_world.translation
    near, far = sorted((BONE_CENTRE, SOFT_CENTRE), key=lambda c: (st.world(c) - cam).length)

    def look(**cue):  # both spheres in the bone level, one flat colour and opacity
        lk = base_look(no_skin=True, min_density=0.3, own_colour=True, colour=(0.6, 0.6, 0.6), opacity=1.0)
        for k, v in cue.items():
            setattr(lk.levels[0].depth_cue, k, v)
        return lk.validate()

    def mean(px, centre):
        col, row, rad = st.disc(centre)
        return srgb_to_linear(px[int(row) - 3 : int(row) + 4, int(col) - 3 : int(col) + 4, :3]).reshape(-1, 3).mean(0)

    plain = st.render(look())
    cued = st.render(look(cue=True, cue_color=(0.0, 0.0, 0.0), cue_strength=1.0))
    kept = {c: mean(cued, c).sum() / mean(plain, c).sum() for c in (near, far)}
    assert kept[far] < kept[near] - 0.2, f"far kept {kept[far]:.2f} of its colour, near {kept[near]:.2f}"
    shifted = st.render(look(shift=True, warm=(1.0, 0.3, 0.1), cool=(0.1, 0.3, 1.0), shift_strength=1.0))
    warmth = {
        c: (mean(shifted, c)[0] / mean(shifted, c)[2]) / (mean(plain, c)[0] / mean(plain, c)[2]) for c in (near, far)
    }
    assert warmth[near] > 1.2 * warmth[far], warmth


def _glass(opacity=0.02, **enhance) -> Look:
    """Both spheres in one translucent flat level (own colour and opacity)."""
    lk = base_look(no_skin=True, min_density=0.3, own_colour=True, colour=(0.2, 0.3, 0.6), opacity=opacity)
    for k, v in enhance.items():
        setattr(lk.levels[0].enhancement, k, v)
    return lk.validate()


def test_silhouette_and_boundary_enhancement_keep_the_outlines_and_clear_the_inside(phantom, tmp_path):
    """Silhouette enhancement leaves a sphere's middle below 30% of the opacity at its rim; boundary
    enhancement (blend 0.75: the homogeneous inside at a quarter of its opacity) raises the rim-to-middle
    opacity contrast at least twofold; both are node values (no rebuild when a power changes)."""
    st = Stage(phantom, tmp_path)
    centre_mask, rim_mask = st.glass_masks(0.25, (0.8, 0.95))

    def alpha(look):
        a = st.render(look)[..., 3].astype(float) / 255
        return a[centre_mask].mean(), a[rim_mask].mean()

    middle, rim = alpha(_glass())
    assert 0.05 < middle < 0.9, f"plain: translucent ({middle:.2f})"
    s_middle, s_rim = alpha(_glass(silhouette=True, silhouette_power=2.0))
    assert s_middle < 0.3 * s_rim, f"silhouette: middle {s_middle:.3f}, rim {s_rim:.3f}"
    b_middle, b_rim = alpha(_glass(boundary=True, boundary_blend=0.75))
    assert b_rim / b_middle > 2 * rim / middle, (rim / middle, b_rim / b_middle)
    tree = st.obj.data.materials[0].node_tree
    count = len(tree.nodes)
    scan_object.apply_look(st.obj, _glass(boundary=True, boundary_blend=0.75, boundary_power=2.0))
    assert len(tree.nodes) == count and tree.nodes["NPR Level 0 Enhance Boundary Power"].outputs[0].default_value == 2.0


def test_levels_have_independent_style_stacks(phantom, tmp_path):
    st = Stage(phantom, tmp_path)

    def raw(lk):  # undenoised: the test compares each pixel's own samples (a denoiser mixes in its neighbours')
        lk.render.denoise = False
        return lk.validate()

    look = base_look()
    look.levels[1].shading = "NONE"
    ref = st.render(raw(look)).astype(int)
    skin_disc, _ = st.mask(SOFT_CENTRE, 0.0, 1.1)
    bone_core, _ = st.mask(BONE_CENTRE, 0.0, 0.8)
    # level A (bone) changes: the skin-only sphere is unchanged, the bone changes
    a = base_look(shading="TWO_TONE")
    a.levels[1].shading = "NONE"
    changed_a = st.render(raw(a)).astype(int)
    assert np.abs(changed_a[skin_disc] - ref[skin_disc]).max() <= 1
    assert np.abs(changed_a[bone_core] - ref[bone_core]).mean() > 20
    # level B (skin) changes, to a loud blue-green: the bone barely moves. What moves is the
    # partial-volume layer on the bone's surface, whose densities (0..0.46) belong to level B by
    # definition (about 3% of the opacity in front of the bone), so the bound is a fraction of
    # the skin's change, not zero.
    b = base_look()
    b.levels[1].shading = "TWO_TONE"
    b.levels[1].two_tone.cool, b.levels[1].two_tone.warm = (0.0, 0.2, 1.0), (0.0, 1.0, 0.2)
    changed_b = st.render(raw(b)).astype(int)
    bone_change = np.abs(changed_b[bone_core] - ref[bone_core])
    skin_change = np.abs(changed_b[skin_disc] - ref[skin_disc])
    assert skin_change.mean() > 10 and skin_change.max() > 80
    assert bone_change.max() <= 8 and bone_change.mean() <= 2.0
    assert bone_change.max() < 0.1 * skin_change.max()


def test_rotated_and_scaled_volume_shades_the_same(phantom, tmp_path):
    """Normals go object -> world: turning and scaling scan and camera together changes nothing."""
    st = Stage(phantom, tmp_path)
    look = base_look(shading="PHONG", contours=True)
    look.lighting.headlight_offset = (-0.35, 0.45)
    ref = st.render(look.validate()).astype(int)
    m = Matrix.Rotation(math.radians(90), 4, "Z") @ Matrix.Rotation(math.radians(180), 4, "Y") @ Matrix.Scale(2.0, 4)
    st.obj.matrix_world = m @ st.obj.matrix_world
    st.camera.matrix_world = m @ st.camera.matrix_world
    cam = st.camera.data
    cam.clip_start, cam.clip_end = cam.clip_start * 2, cam.clip_end * 2
    turned = st.render(look).astype(int)
    diff = np.abs(turned - ref)
    assert (diff > 8).any(axis=2).mean() < 0.02, f"{(diff > 8).any(axis=2).mean():.1%} pixels differ"
    assert diff.mean() < 1.5


def test_a_scaled_scan_keeps_its_depth_cueing_and_line_widths(phantom, tmp_path):
    """Depth cueing spans the scan's depth and pixel-width lines keep their pixels, whatever the object's
    scale: both read the scale as a number (a driver on the object), which a rebuilt material keeps and
    a material built by an earlier version gets when a look is next applied."""
    from shader_nodes import material as material_nodes

    st = Stage(phantom, tmp_path)
    look = base_look(shading="PHONG", contours=True)
    look.levels[0].contours.width_mode = "PIXELS"
    cue = look.levels[0].depth_cue
    cue.cue, cue.cue_color, cue.cue_strength = True, (0.0, 0.0, 0.0), 1.0
    look.validate()
    ref = st.render(look).astype(int)
    m = Matrix.Scale(2.0, 4)
    st.obj.matrix_world = m @ st.obj.matrix_world
    st.camera.matrix_world = m @ st.camera.matrix_world
    cam = st.camera.data
    cam.clip_start, cam.clip_end = cam.clip_start * 2, cam.clip_end * 2
    mat = st.obj.data.materials[0]
    material_nodes.build_npr_material(mat.name, look, st.meta, material=mat)  # a rebuild keeps the binding
    assert material_nodes.bound_object(mat) is st.obj
    del mat.node_tree[material_nodes.VERSION_KEY]  # as built before: rebuilt, and bound, on the next look
    scaled = st.render(look).astype(int)
    assert mat.node_tree[material_nodes.VERSION_KEY] == material_nodes.VERSION
    assert material_nodes.bound_object(mat) is st.obj
    diff = np.abs(scaled - ref)
    assert (diff > 8).any(axis=2).mean() < 0.02, f"{(diff > 8).any(axis=2).mean():.1%} pixels differ"
    assert diff.mean() < 1.5


def test_xtoon_reads_texture_at_light_and_depth(phantom, tmp_path):
    """A texture black on the far half (D < 0.5) and white near: near tissue white, far tissue black."""
    st = Stage(phantom, tmp_path)
    img = np.zeros((32, 32, 3), dtype=np.uint8)
    img[:16] = 255  # top rows = D near 1 (near side)
    path = tmp_path / "near_white.png"
    Image.fromarray(img).save(path)
    # look from the right: the soft-tissue sphere is nearer to the camera than the bone sphere
    st.camera = camera_mod.frame_camera(st.scene, st.obj, "RIGHT")
    look = base_look(shading="XTOON")
    look.levels[0].xtoon.texture = str(path)
    look.levels[1].shading = "XTOON"
    look.levels[1].xtoon.texture = str(path)
    look.transfer_function.skin.opacity = 0.6
    px = st.render(look.validate())
    near = lum(px)[px[..., 3] > 200]
    assert near.size > 100
    # with both spheres on the view axis, the near one hides the far: the visible colour comes from
    # the near (white) half of the texture; now swap the texture's halves and it turns black
    flipped = tmp_path / "near_black.png"
    Image.fromarray(255 - img).save(flipped)
    look.levels[0].xtoon.texture = look.levels[1].xtoon.texture = str(flipped)
    px2 = st.render(look.validate())
    assert lum(px)[px[..., 3] > 200].mean() > 0.6
    assert lum(px2)[px2[..., 3] > 200].mean() < 0.2


def _flat(tmp_path, name, left, right=None, top=None):
    """A square image: ``left``/``right`` halves (or ``left`` on top, ``top`` given, below)."""
    img = np.zeros((64, 64, 3), dtype=np.uint8)
    img[:] = left
    if right is not None:
        img[:, 32:] = right
    if top is not None:
        img[:32] = top
    path = tmp_path / f"{name}.png"
    Image.fromarray(img).save(path)
    return str(path)


def _halves(st, px):
    """Mean RGB of the bone sphere's left and right, top and bottom halves in the image."""
    col, row, rad = st.disc(BONE_CENTRE)
    yy, xx = np.mgrid[0:H, 0:W]
    dx, dy = xx + 0.5 - col, yy + 0.5 - row
    inside = (np.hypot(dx, dy) < 0.85 * rad) & (px[..., 3] > 200)
    rgb = px[..., :3].astype(float)
    return {
        k: rgb[inside & m].mean(axis=0)
        for k, m in (
            ("left", dx < -0.15 * rad),
            ("right", dx > 0.15 * rad),
            ("top", dy < -0.15 * rad),
            ("bottom", dy > 0.15 * rad),
        )
    }


def test_matcap_looks_up_the_camera_space_normal(phantom, tmp_path):
    """A lit sphere red on its right half and blue on its left: the bone sphere's right-facing side
    red in the image, from any camera (orbited, or rolled about its axis: camera-space lookup); one
    red on top: its upper side red."""
    st = Stage(phantom, tmp_path)
    look = base_look(shading="MATCAP", no_skin=True)
    look.levels[0].matcap.sphere = _flat(tmp_path, "red_right", (0, 0, 255), right=(255, 0, 0))
    for view, roll in (("ANTERIOR", 0.0), ("SUPERIOR", 0.0), ("ANTERIOR", 90.0), ("POSTERIOR", 30.0)):
        st.camera = camera_mod.frame_camera(st.scene, st.obj, view)
        bpy.context.view_layer.update()
        st.camera.matrix_world = st.camera.matrix_world @ Matrix.Rotation(math.radians(roll), 4, "Z")
        bpy.context.view_layer.update()
        h = _halves(st, st.render(look.validate()))
        assert h["right"][0] > 200 and h["right"][2] < 40, (view, roll, h)
        assert h["left"][2] > 200 and h["left"][0] < 40, (view, roll, h)
    st.camera = camera_mod.frame_camera(st.scene, st.obj, "ANTERIOR")
    look.levels[0].matcap.sphere = _flat(tmp_path, "red_top", (0, 0, 255), top=(255, 0, 0))
    h = _halves(st, st.render(look.validate()))
    assert h["top"][0] > 200 and h["bottom"][2] > 200, h


def test_matcap_style_transfer_function_blends_spheres_by_density(phantom, tmp_path):
    """Two spheres across the bone level blend by the samples' position in the level's densities (the
    visible samples lie in the bone's blurred surface, from its threshold up): moving the second
    sphere's position down makes the bone bluer, to the second sphere alone; a third beyond it."""
    st = Stage(phantom, tmp_path)
    look = base_look(shading="MATCAP", no_skin=True)
    m = look.levels[0].matcap
    m.sphere, m.sphere_2 = _flat(tmp_path, "red", (255, 0, 0)), _flat(tmp_path, "blue", (0, 0, 255))
    m.spheres = 2
    shares = []
    for second in (1.0, 0.5, 0.25, 0.02):
        m.at = [0.0, second, 1.0]
        h = _halves(st, st.render(look.validate()))
        lin = srgb_to_linear((h["left"] + h["right"]) / 2)
        assert lin[0] + lin[2] == pytest.approx(1.0, abs=0.05) and lin[1] < 0.01, lin
        shares.append(lin[2])
    assert 0.1 < shares[0] < 0.9, shares
    assert all(b > a + 0.05 for a, b in zip(shares[:-1], shares[1:-1])) and shares[-1] > 0.97, shares
    m.spheres = 3
    m.sphere_3 = _flat(tmp_path, "green", (0, 255, 0))
    m.at = [0.0, 0.01, 0.02]
    h = _halves(st, st.render(look.validate()))
    assert h["left"][1] > 245 and h["left"][0] < 10, "the third sphere beyond its position"
    m.at = [0.0, 0.5, 0.5]
    with pytest.raises(LookError, match="must rise"):
        look.validate()


def _line_widths(st, px, centre, radius):
    """Mean width in pixels of the dark contour across the sphere's rim, left and right, on the rows
    through its centre."""
    L, A = lum(px), px[..., 3]
    col, row, rad = st.disc(centre)
    rad *= radius / RADIUS
    xs = np.arange(W) + 0.5 - col
    widths = []
    for r in range(int(row) - 3, int(row) + 4):
        line = (L[r] < 0.25) & (A[r] > 100) & (np.abs(xs) < rad + 4)
        widths += [int((line & (xs < 0)).sum()), int((line & (xs > 0)).sum())]
    return float(np.mean(widths))


def test_contours_of_a_width_in_pixels_keep_it_on_any_curvature(tmp_path):
    """Two spheres, radii 24 and 12 mm: the plain |n.v| <= t contour is wider on the larger (its width
    follows the radius), the curvature-corrected one keeps the width asked for on both (within 30%),
    with a perspective and an orthographic camera."""
    prepared = prepare_volume(write_two_spheres(tmp_path / "two.mha"), ImportSettings(), tmp_path / "cache")
    st = Stage(prepared, tmp_path)
    (big, r_big), (small, r_small) = TWO_SPHERES
    look = base_look(shading="NONE", no_skin=True, contours=True)
    ct = look.levels[0].contours
    ct.threshold, ct.width, ct.strength, ct.color = 0.5, 4.0, 1.0, (0.0, 0.0, 0.0)
    plain = st.render(look.validate())
    w_big, w_small = _line_widths(st, plain, big, r_big), _line_widths(st, plain, small, r_small)
    assert w_big > 1.4 * w_small, (w_big, w_small)
    assert not any(n.endswith(".vdb") and "-L" in n for n in os.listdir(tmp_path / "cache")), "no curvature yet"
    ct.width_mode = "PIXELS"
    for camera_type in ("PERSP", "ORTHO"):
        st.camera.data.type, st.camera.data.ortho_scale = camera_type, 0.15
        px = st.render(look.validate())
        w_big, w_small = _line_widths(st, px, big, r_big), _line_widths(st, px, small, r_small)
        assert abs(w_big - w_small) < 0.3 * max(w_big, w_small), (camera_type, w_big, w_small)
        assert 0.6 * 4.0 < w_small < 1.4 * 4.0 and 0.6 * 4.0 < w_big < 1.4 * 4.0, (camera_type, w_big, w_small)
    assert any("-L" in n for n in os.listdir(tmp_path / "cache")), "the curvature grids, derived once per scan"
    ct.width = 8.0
    px = st.render(look.validate())
    assert _line_widths(st, px, small, r_small) > 1.5 * w_small, "the width follows the setting"


def test_a_levels_opacity_parts_leave_the_other_levels_alone(phantom, tmp_path):
    """With opacity parts each level's closure carries its own opacity, behind its own gate (so a
    sample evaluates its own level's parts only): enhancement on the bone changes nothing on the
    soft-tissue sphere, which is all skin level."""
    from shader_nodes import handle

    st = Stage(phantom, tmp_path)
    look = base_look(shading="NONE")
    plain = st.render(look.validate())
    look.levels[0].enhancement.silhouette = look.levels[0].enhancement.boundary = True
    enhanced = st.render(look.validate())
    nodes = handle.NprMaterial(st.obj.data.materials[0]).nodes
    assert {"NPR Skip Transparent 0", "NPR Skip Transparent 1"} <= set(nodes.keys())
    soft, _ = st.mask(SOFT_CENTRE, 0.0, 0.9)
    bone, _ = st.mask(BONE_CENTRE, 0.0, 0.9)
    diff = np.abs(plain[soft].astype(int) - enhanced[soft].astype(int))
    assert diff.max() <= 4, diff.max()
    assert np.abs(plain[bone].astype(int) - enhanced[bone].astype(int)).max() > 20, "the bone's are applied"


def test_a_levels_opacity_scale_fades_it_alone(phantom, tmp_path):
    """The skin level at opacity_scale 0.25: the soft-tissue sphere (all skin level) lets through
    clearly more of the background, the bone sphere's middle is as it was."""
    st = Stage(phantom, tmp_path)
    look = base_look(shading="NONE")
    plain = st.render(look.validate())
    look.levels[1].opacity_scale = 0.25
    faint = st.render(look.validate())
    soft, _ = st.mask(SOFT_CENTRE, 0.0, 0.8)
    bone, _ = st.mask(BONE_CENTRE, 0.0, 0.5)
    a_plain, a_faint = plain[soft][:, 3].mean(), faint[soft][:, 3].mean()
    assert a_faint < 0.7 * a_plain, (a_faint, a_plain)
    assert np.abs(plain[bone].astype(int) - faint[bone].astype(int)).max() <= 8


def test_scans_imported_before_pipeline_7_keep_their_gradient_grid():
    """Older caches hold a unit-normal grid and a gradient grid: a material built for one reads the
    gradient grid; one for this pipeline takes the gradient from the normal grid's length."""
    from shader_nodes.material import build_npr_material

    bpy.ops.wm.read_factory_settings(use_empty=True)
    look = Look()
    look.levels[0].enhancement.boundary = True
    meta = {"version": 6, "scale": 0.001, "voxel_size": 0.001, "bounds": [[0, 0, 0], [1, 1, 1]]}
    old = build_npr_material("old", look.validate(), meta)
    new = build_npr_material("new", look.validate(), dict(meta, version=7))
    assert "NPR gradient" in old.node_tree.nodes and "NPR gradient" not in new.node_tree.nodes


def test_styles2_gallery_panels_each_change_the_kinds_look():
    """``gallery --styles2``: a row per scan (CT head, MRI brain), each panel its kind's look with one
    change of the lit spheres, enhancement, depth cueing or pixel-width contours, all valid looks."""
    from support.paths import SHARED_DATA, shared

    from npr_anatomy_addon.look import gallery_looks

    shared("mri_brain", "T2.nii.gz")
    items = gallery_looks.styles2_items(SHARED_DATA)
    n = len(gallery_looks.STYLES2_PANELS)
    assert len(items) == 2 * n
    for row in (items[:n], items[n:]):
        base = row[0][3].to_dict()
        dicts = [it[3].to_dict() for it in row[1:]]
        assert all(d != base for d in dicts) and len({repr(d) for d in dicts}) == n - 1
    assert {it[3].levels[0].shading for it in items} >= {"MATCAP"}
