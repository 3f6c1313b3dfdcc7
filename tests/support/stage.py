# SPDX-License-Identifier: GPL-3.0-or-later
"""A stage for style tests: the phantom in a fresh file, a framing camera, Cycles or EEVEE; renders looks
and measures where the phantom's spheres land in the picture."""

from __future__ import annotations

import math

import bpy
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector
from PIL import Image

from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from support.phantom import BONE_CENTRE, RADIUS, SOFT_CENTRE

W, H = 256, 128


def srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


class Stage:
    """A fresh file with the phantom, a framing camera and Cycles set up; renders looks."""

    def __init__(self, prepared, tmp_path, engine="CYCLES", quality="FINAL", size=(W, H), froxel_budget=0):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = bpy.context.scene
        self.obj = scan_object.create_scan_object(prepared)
        self.w, self.h = size
        self.scene.render.resolution_x, self.scene.render.resolution_y = size
        self.engine, self.quality, self.budget = engine, quality, froxel_budget
        render_mod.configure_render(self.scene, self.obj, quality, engine)
        self.camera = camera_mod.frame_camera(self.scene, self.obj, "ANTERIOR")
        self.tmp = tmp_path
        self.count = 0
        self.meta = scan_object.scan_meta(self.obj)

    def render(self, look: Look):
        scan_object.apply_look(self.obj, look)
        render_mod.configure_render(self.scene, self.obj, self.quality, self.engine, look, self.budget)
        self.count += 1
        path = self.tmp / f"r{self.count}.png"
        render_mod.render_to_file(self.scene, str(path))
        return np.asarray(Image.open(path).convert("RGBA"))

    def world(self, zyx):
        """World position of a phantom voxel index (z, y, x)."""
        lo = np.array(self.meta["bounds"][0])
        p = lo + (np.array(zyx[::-1]) + 0.5) * 0.001
        return self.obj.matrix_world @ Vector(p)

    def disc(self, centre_zyx):
        """Pixel centre (col, row from top) and pixel radius of a phantom sphere."""
        c = self.world(centre_zyx)
        cam_right = self.camera.matrix_world.to_3x3() @ Vector((1, 0, 0))
        edge = c + cam_right * RADIUS * 0.001
        pc = world_to_camera_view(self.scene, self.camera, c)
        pe = world_to_camera_view(self.scene, self.camera, edge)
        col, row = pc.x * self.w, (1 - pc.y) * self.h
        return col, row, abs(pe.x - pc.x) * self.w

    def mask(self, centre_zyx, r0, r1):
        col, row, rad = self.disc(centre_zyx)
        yy, xx = np.mgrid[0 : self.h, 0 : self.w]
        r = np.hypot(xx + 0.5 - col, yy + 0.5 - row) / rad
        return (r >= r0) & (r < r1), r

    def glass_masks(self, inner, outer):
        """A transparent film (alpha is the opacity), and the masks of the soft sphere's middle (r < inner
        of its radius) and rim (outer .. 1)."""
        self.scene.render.film_transparent = True
        bpy.context.view_layer.update()  # the camera's matrix, for the masks
        return self.mask(SOFT_CENTRE, 0.0, inner)[0], self.mask(SOFT_CENTRE, outer[0], outer[1])[0]

    def add_sun(self, direction):
        """A sun light whose +Z axis (the direction towards the light) is ``direction``."""
        data = bpy.data.lights.new("Key", "SUN")
        ob = bpy.data.objects.new("Key", data)
        self.scene.collection.objects.link(ob)
        ob.rotation_euler = Vector(direction).to_track_quat("Z", "Y").to_euler()
        return ob


def base_look(**bone) -> Look:
    look = Look()
    look.transfer_function.skin.opacity = 0.0 if bone.pop("no_skin", False) else look.transfer_function.skin.opacity
    lv = look.levels[0]
    lv.contours.enabled = bone.pop("contours", False)
    lv.shading = bone.pop("shading", "NONE")
    look.lighting.headlight_offset = (0.0, 0.0)
    for k, v in bone.items():
        setattr(lv, k, v)
    return look.validate()


def lum(px):
    lin = srgb_to_linear(px[..., :3])
    return lin @ np.array([0.2126, 0.7152, 0.0722])


TOON_TONES = np.array([0.35, 0.6, 0.8, 1.0])


def toon_measures(st):
    """A four-tone toon bone sphere rendered: (each inner pixel's tone, its distance to the nearest set
    tone, the mean tone of rings of 0.15 radius from the centre out)."""
    look = base_look(shading="TOON", no_skin=True)
    look.levels[0].toon.thresholds = [0.45, 0.75, 0.92]
    look.levels[0].toon.tones = list(TOON_TONES)
    px = st.render(look.validate())
    inside, r = st.mask(BONE_CENTRE, 0.0, 0.88)
    colour = np.array(look.transfer_function.bone.color) @ np.array([0.2126, 0.7152, 0.0722])
    tone = lum(px)[inside] / colour
    nearest = np.abs(tone[:, None] - TOON_TONES[None, :]).min(axis=1)
    rings = [tone[(r[inside] >= a) & (r[inside] < a + 0.15)].mean() for a in np.arange(0.0, 0.88, 0.15)]
    return tone, nearest, rings


def contour_renders(st):
    """The bone sphere's luminance with contours on and off, and its rim (where the off render is opaque)
    and core masks."""
    on = st.render(base_look(contours=True, no_skin=True))
    off = st.render(base_look(contours=False, no_skin=True))
    # |n.v| <= 0.3 on a sphere seen from the front is the outer ring r > sin(acos(0.3)) = 0.95 R
    rim = st.mask(BONE_CENTRE, 0.93, 1.0)[0] & (off[..., 3] > 200)
    return lum(on), lum(off), rim, st.mask(BONE_CENTRE, 0.0, 0.6)[0]


def sun_look(st, shading):
    """A look of ``shading`` on the bone, lit by a sun from the patient's right (image left): (look, sun)."""
    sun = st.add_sun((-1.0, -0.3, 0.0))
    look = base_look(shading=shading, no_skin=True)
    look.lighting.mode, look.lighting.light = "OBJECT", sun.name
    return look, sun


def hatch_measures(st, px):
    """(stroke period in px, spread of a shadowed patch, spread of a lit patch) of a hatched bone sphere."""
    col, row, rad = st.disc(BONE_CENTRE)
    L = lum(px)

    def patch(cx, half=16):
        p = L[int(row) - half : int(row) + half, int(cx) - half : int(cx) + half]
        return p - p.mean()

    shadow = patch(col + 0.42 * rad)
    lit = patch(col - 0.72 * rad, half=6)  # n.l > 0.75 there: above every hatch threshold
    win = np.hanning(shadow.shape[0])[:, None] * np.hanning(shadow.shape[1])[None, :]
    f = np.abs(np.fft.fftshift(np.fft.fft2(shadow * win)))
    f[shadow.shape[0] // 2, shadow.shape[1] // 2] = 0
    iy, ix = np.unravel_index(np.argmax(f), f.shape)
    fy, fx = (iy - shadow.shape[0] // 2) / shadow.shape[0], (ix - shadow.shape[1] // 2) / shadow.shape[1]
    return 1 / math.hypot(fx, fy), shadow.std(), lit.std()


def _spearman(a, b):
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    return float(np.corrcoef(ra, rb)[0, 1])


def warmth_across(st, px):
    """(columns, warmth: linear red - blue) along the bone sphere's middle row, over 0.85 of its radius."""
    col, row, rad = st.disc(BONE_CENTRE)
    xs = np.arange(int(col - 0.85 * rad), int(col + 0.85 * rad))
    lin = srgb_to_linear(px[int(row), xs, :3])
    return xs, lin[:, 0] - lin[:, 2]
