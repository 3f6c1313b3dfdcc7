# SPDX-License-Identifier: GPL-3.0-or-later
"""The framing camera: view presets in patient directions, orbit and zoom, fitted to the scan."""

from __future__ import annotations

import math
from typing import Any

import bpy
from mathutils import Matrix, Vector

from .scan_object import scan_info

CAMERA_NAME = "NPR Anatomy Camera"


def world_bounds(obj: bpy.types.Object, key: str = "bounds") -> tuple[Vector, Vector]:
    """World-space box of a scan object from its metadata (exact, unlike bound_box before evaluation).

    ``key``: "bounds" (the whole grid) or "tissue_bounds" (voxels above the air threshold).
    """
    lo, hi = scan_info(obj).box(key)
    corners = [obj.matrix_world @ Vector((x, y, z)) for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
               for z in (lo[2], hi[2])]
    return (Vector(tuple(min(c[i] for c in corners) for i in range(3))),
            Vector(tuple(max(c[i] for c in corners) for i in range(3))))

# View directions: where the camera sits, seen from the scan's centre (Blender axes: patient
# left = +X, posterior = +Y, superior = +Z).
VIEWS = {
    "ANTERIOR": Vector((0, -1, 0)), "POSTERIOR": Vector((0, 1, 0)),
    "LEFT": Vector((1, 0, 0)), "RIGHT": Vector((-1, 0, 0)),
    "SUPERIOR": Vector((0, 0, 1)), "INFERIOR": Vector((0, 0, -1)),
}


def frame_camera(scene: bpy.types.Scene, obj: bpy.types.Object, view: str = "ANTERIOR", margin: float = 1.08,
                 camera: bpy.types.Object | None = None,
                 azimuth: float = 0.0, elevation: float = 0.0, zoom: float = 1.0) -> bpy.types.Object:
    """Point a camera at ``obj`` from ``view`` so the whole scan fits the frame; returns the camera.

    ``azimuth``/``elevation`` (degrees) orbit from the preset about the vertical axis and upwards;
    ``zoom`` > 1 moves closer. Works at any Blender scale: distance and clipping follow the scan's size.
    """
    lo, hi = world_bounds(obj, "tissue_bounds")
    centre = (lo + hi) / 2
    if camera is None:
        camera = scene.objects.get(CAMERA_NAME)
    if camera is None:
        cam_data = bpy.data.cameras.new(CAMERA_NAME)
        camera = bpy.data.objects.new(CAMERA_NAME, cam_data)
        scene.collection.objects.link(camera)
    cam = camera.data
    cam.type = "PERSP"
    cam.lens = 50.0
    cam.sensor_fit = "AUTO"
    width = scene.render.resolution_x * scene.render.pixel_aspect_x
    height = scene.render.resolution_y * scene.render.pixel_aspect_y
    # half field-of-view tangents; with AUTO fit the sensor width spans the longer image side
    t_long = cam.sensor_width / (2 * cam.lens)
    tx, ty = (t_long, t_long * height / width) if width >= height else (t_long * width / height, t_long)
    direction = VIEWS[view].copy()
    # horizontal views keep the head up; views along the body axis keep the face at the top
    up = Vector((0, 0, 1)) if abs(direction.z) < 0.9 else Vector((0, -1, 0))
    if azimuth or elevation:
        direction = Matrix.Rotation(math.radians(azimuth), 3, up) @ direction
        side = direction.cross(up).normalized()
        direction = Matrix.Rotation(math.radians(elevation), 3, side) @ direction
    rot = _look_rotation(-direction, up)
    # fit the box's corners: in camera axes (right, up, back), each needs |x| <= tx * depth
    corners = [Vector((x, y, z)) - centre for x in (lo.x, hi.x) for y in (lo.y, hi.y) for z in (lo.z, hi.z)]
    inv = rot.transposed()
    cam_pts = [inv @ c for c in corners]
    distance = max(max(abs(p.x) / tx + p.z, abs(p.y) / ty + p.z) for p in cam_pts) * margin / zoom
    camera.location = centre + direction * distance
    camera.rotation_euler = rot.to_euler()
    radius = (hi - lo).length / 2
    cam.clip_start = max(distance - radius * 1.5, distance * 0.01)
    cam.clip_end = distance + radius * 1.5
    scene.camera = camera
    return camera


def frame_view(scene: bpy.types.Scene, obj: bpy.types.Object, cam: Any) -> bpy.types.Object:
    """:func:`frame_camera` for an illustration's camera settings (``illustration.Camera``)."""
    return frame_camera(scene, obj, cam.view, azimuth=cam.azimuth, elevation=cam.elevation, zoom=cam.zoom)


def _look_rotation(forward: Vector, up: Vector) -> Matrix:
    f = forward.normalized()
    r = f.cross(up).normalized()
    u = r.cross(f)
    return Matrix((r, u, -f)).transposed()


