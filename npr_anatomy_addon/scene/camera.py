# SPDX-License-Identifier: GPL-3.0-or-later
"""The framing camera: view presets in patient directions, orbit and zoom, fitted to the scan."""

from __future__ import annotations

import copy
import math
from typing import Any

import bpy
import numpy as np
from mathutils import Matrix, Vector

from .scan_object import scan_info

CAMERA_NAME = "NPR Anatomy Camera"


def world_bounds(obj: bpy.types.Object, key: str = "bounds") -> tuple[Vector, Vector]:
    """World-space box of a scan object from its metadata (exact, unlike bound_box before evaluation).

    ``key``: "bounds" (the whole grid) or "tissue_bounds" (voxels above the air threshold).
    """
    lo, hi = scan_info(obj).box(key)
    corners = [
        obj.matrix_world @ Vector((x, y, z)) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])
    ]
    return (
        Vector(tuple(min(c[i] for c in corners) for i in range(3))),
        Vector(tuple(max(c[i] for c in corners) for i in range(3))),
    )


# View directions: where the camera sits, seen from the scan's centre (Blender axes: patient
# left = +X, posterior = +Y, superior = +Z).
VIEWS = {
    "ANTERIOR": Vector((0, -1, 0)),
    "POSTERIOR": Vector((0, 1, 0)),
    "LEFT": Vector((1, 0, 0)),
    "RIGHT": Vector((-1, 0, 0)),
    "SUPERIOR": Vector((0, 0, 1)),
    "INFERIOR": Vector((0, 0, -1)),
}


def frame_camera(
    scene: bpy.types.Scene,
    obj: bpy.types.Object,
    view: str = "ANTERIOR",
    margin: float = 1.08,
    camera: bpy.types.Object | None = None,
    azimuth: float = 0.0,
    elevation: float = 0.0,
    zoom: float = 1.0,
    points: np.ndarray | None = None,
    fill: float = 0.9,
    reserve: tuple = (0.0, 0.0),
    orbit: bool = False,
) -> bpy.types.Object:
    """Point a camera at ``obj`` from ``view``; returns the camera.

    Without ``points`` the whole tissue box fits the frame (``margin``). With ``points`` (world space: what
    the look shows, ``volume.visible``) their image is centred and fills ``fill`` of the frame's smaller side
    (after ``reserve``: the shares of the width kept free on the left and right, for label columns).
    ``orbit``: a turntable's frame: aimed at the points' centre from the distance that fits them from every
    azimuth, so the frames of one turn share centre and distance.
    ``azimuth``/``elevation`` (degrees) orbit from the preset about the vertical axis and upwards;
    ``zoom`` > 1 moves closer. Works at any Blender scale: distance and clipping follow the scan's size.
    """
    lo, hi = world_bounds(obj, "tissue_bounds")
    camera = _the_camera(scene, camera)
    cam = camera.data
    cam.type = "PERSP"
    cam.lens = 50.0
    cam.sensor_fit = "AUTO"
    width = scene.render.resolution_x * scene.render.pixel_aspect_x
    height = scene.render.resolution_y * scene.render.pixel_aspect_y
    # half field-of-view tangents; with AUTO fit the sensor width spans the longer image side
    t_long = cam.sensor_width / (2 * cam.lens)
    tx, ty = (t_long, t_long * height / width) if width >= height else (t_long * width / height, t_long)
    direction, up = _direction(view, azimuth, elevation)
    rot = _look_rotation(-direction, up)
    if points is not None and len(points):
        frame = _Frame(np.array(rot), (tx, ty), (width, height), fill, reserve)
        if orbit:
            location = _orbit_fit(frame, points, view, azimuth, elevation)
        else:
            location = frame.fit(points, _np(lo + hi) / 2 + _np(direction) * (hi - lo).length)
        centre = Vector(location) - direction * frame.depth
        distance = frame.depth / zoom
    else:
        centre = (lo + hi) / 2
        # fit the box's corners: in camera axes (right, up, back), each needs |x| <= tx * depth
        corners = [Vector((x, y, z)) - centre for x in (lo.x, hi.x) for y in (lo.y, hi.y) for z in (lo.z, hi.z)]
        inv = rot.transposed()
        cam_pts = [inv @ c for c in corners]
        distance = max(max(abs(p.x) / tx + p.z, abs(p.y) / ty + p.z) for p in cam_pts) * margin / zoom
    camera.location = centre + direction * distance
    camera.rotation_euler = rot.to_euler()
    radius = (hi - lo).length / 2
    to_box = (camera.location - (lo + hi) / 2).length
    cam.clip_start = max(to_box - radius * 1.5, distance * 0.01)
    cam.clip_end = to_box + radius * 1.5
    scene.camera = camera
    return camera


def _the_camera(scene: bpy.types.Scene, camera: bpy.types.Object | None) -> bpy.types.Object:
    """``camera``, else the add-on's own (made once): a camera the user made is never moved."""
    if camera is None:
        camera = scene.objects.get(CAMERA_NAME)
    if camera is None:
        camera = bpy.data.objects.new(CAMERA_NAME, bpy.data.cameras.new(CAMERA_NAME))
        scene.collection.objects.link(camera)
    return camera


def _direction(view: str, azimuth: float, elevation: float) -> tuple[Vector, Vector]:
    """(where the camera sits from the subject, the image's up) of a preset and an orbit from it."""
    direction = VIEWS[view].copy()
    # horizontal views keep the head up; views along the body axis keep the face at the top
    up = Vector((0, 0, 1)) if abs(direction.z) < 0.9 else Vector((0, -1, 0))
    if azimuth or elevation:
        direction = Matrix.Rotation(math.radians(azimuth), 3, up) @ direction
        side = direction.cross(up).normalized()
        direction = Matrix.Rotation(math.radians(elevation), 3, side) @ direction
    return direction, up


def _np(v: Vector) -> np.ndarray:
    return np.array(v[:], dtype=float)


class _Frame:
    """The image of points through a perspective camera of rotation ``rot`` (columns: right, up, back) and
    half field-of-view tangents ``tan``, in pixels of ``size``; the target: a square of ``fill`` of the
    smaller side of the part of the frame ``reserve`` leaves, centred in it."""

    def __init__(self, rot: np.ndarray, tan: tuple, size: tuple, fill: float, reserve: tuple) -> None:
        self.rot, self.tan, self.size = rot, tan, size
        left, right = reserve
        self.x0 = (left - right) * size[0] / 2  # the free part's centre, pixels right of the middle
        self.half = fill * min(size[0] * (1 - left - right), size[1]) / 2
        self.depth = 1.0

    def turned(self, rot: np.ndarray) -> _Frame:
        """The same target through a camera of rotation ``rot``."""
        out = copy.copy(self)
        out.rot = rot
        return out

    def image(self, points: np.ndarray, location: np.ndarray) -> tuple:
        """(pixel x, pixel y from the middle, depths) of ``points`` seen from ``location``."""
        q = (points - location) @ self.rot
        depth = np.maximum(-q[:, 2], 1e-9)
        return (
            q[:, 0] / depth / self.tan[0] * self.size[0] / 2,
            q[:, 1] / depth / self.tan[1] * self.size[1] / 2,
            depth,
        )

    def fit(self, points: np.ndarray, location: np.ndarray, aimed: np.ndarray | None = None) -> np.ndarray:
        """The camera location (from the start ``location``) that centres the points' image and makes it fill
        the target; ``aimed``: keep the camera aimed at this point (only the distance changes)."""
        right, up, back = self.rot[:, 0], self.rot[:, 1], self.rot[:, 2]
        for _ in range(40):
            x, y, depth = self.image(points, location)
            mid_depth = float(np.median(depth))
            if aimed is None:
                mx, my = (x.min() + x.max()) / 2 - self.x0, (y.min() + y.max()) / 2
                scale = max(x.max() - x.min(), y.max() - y.min()) / 2 / self.half
            else:
                mx = my = 0.0
                scale = max(np.abs(x - self.x0).max(), np.abs(y).max()) / self.half
            shift = (
                mx * self.tan[0] / (self.size[0] / 2) * right + my * self.tan[1] / (self.size[1] / 2) * up
            ) * mid_depth
            location = location + shift + back * mid_depth * (scale - 1.0)
            if abs(scale - 1.0) < 1e-4 and abs(mx) < 1e-3 and abs(my) < 1e-3:
                break
        target = points.mean(axis=0) if aimed is None else aimed
        self.depth = float((location - target) @ back)
        return location


def _orbit_fit(frame: _Frame, points: np.ndarray, view: str, azimuth: float, elevation: float) -> np.ndarray:
    """A turntable frame's location: aimed at the points' box centre, at the largest distance any of 24
    azimuths needs (the same 24 for every frame of the turn, so they share the distance)."""
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    depths = []
    for k in range(24):
        d, up = _direction(view, 15.0 * k, elevation)
        f = frame.turned(np.array(_look_rotation(-d, up)))
        f.fit(points, centre + _np(d) * np.ptp(points, axis=0).max() * 3, aimed=centre)
        depths.append(f.depth)
    d, _ = _direction(view, azimuth, elevation)
    frame.depth = max(depths)
    return centre + _np(d) * frame.depth


def frame_view(scene: bpy.types.Scene, obj: bpy.types.Object, cam: Any) -> bpy.types.Object:
    """:func:`frame_camera` for an illustration's camera settings (``illustration.Camera``)."""
    return frame_camera(scene, obj, cam.view, azimuth=cam.azimuth, elevation=cam.elevation, zoom=cam.zoom)


def _look_rotation(forward: Vector, up: Vector) -> Matrix:
    f = forward.normalized()
    r = f.cross(up).normalized()
    u = r.cross(f)
    return Matrix((r, u, -f)).transposed()
