# SPDX-License-Identifier: GPL-3.0-or-later
"""A stage for style tests: the phantom in a fresh file, a framing camera, Cycles or EEVEE; renders looks
and measures where the phantom's spheres land in the picture."""

from __future__ import annotations

import bpy
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector
from PIL import Image

from npr_anatomy_addon.look.model import Look
from npr_anatomy_addon.render import engine as render_mod
from npr_anatomy_addon.scene import camera as camera_mod
from npr_anatomy_addon.scene import scan_object
from support.phantom import RADIUS, SOFT_CENTRE

W, H = 256, 128


def srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


class Stage:
    """A fresh file with the phantom, a framing camera and Cycles set up; renders looks."""

    def __init__(self, prepared, tmp_path, engine="CYCLES"):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = bpy.context.scene
        self.obj = scan_object.create_scan_object(prepared)
        self.scene.render.resolution_x, self.scene.render.resolution_y = W, H
        self.engine = engine
        render_mod.configure_render(self.scene, self.obj, "FINAL", engine)
        self.camera = camera_mod.frame_camera(self.scene, self.obj, "ANTERIOR")
        self.tmp = tmp_path
        self.count = 0
        self.meta = scan_object.scan_meta(self.obj)

    def render(self, look: Look):
        scan_object.apply_look(self.obj, look)
        render_mod.configure_render(self.scene, self.obj, "FINAL", self.engine, look)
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
        col, row = pc.x * W, (1 - pc.y) * H
        return col, row, abs(pe.x - pc.x) * W

    def mask(self, centre_zyx, r0, r1):
        col, row, rad = self.disc(centre_zyx)
        yy, xx = np.mgrid[0:H, 0:W]
        r = np.hypot(xx + 0.5 - col, yy + 0.5 - row) / rad
        return (r >= r0) & (r < r1), r

    def glass_masks(self, inner, outer):
        """A transparent film (alpha is the opacity), and the masks of the soft sphere's middle (r < inner
        of its radius) and rim (outer .. 1)."""
        self.scene.render.film_transparent = True
        bpy.context.view_layer.update()   # the camera's matrix, for the masks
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
