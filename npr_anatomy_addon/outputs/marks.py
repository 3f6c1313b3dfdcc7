# SPDX-License-Identifier: GPL-3.0-or-later
"""Optional marks on a rendered illustration: a scale bar in real millimetres and an orientation
marker (which way the patient's L/R, A/P, S/I point in the picture), and the same directions in
words for the panel.

``plan`` measures them in the scene (Blender: the camera's projection of the scan); ``draw`` paints
them onto the written PNG with Pillow, so the panel's asynchronous render can draw them after the
render finished. The scan is real size: millimetres come from the import scale.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector
from PIL import Image, ImageDraw, ImageFont

from ..core.files import replaced_atomically
from ..scene.camera import world_bounds
from ..scene.scan_object import scan_info

BAR_STEPS_MM = (1, 2, 5, 10, 20, 50, 100, 200, 500)
# patient directions (LPS = the scan's object axes in Blender) with the opposite letter and names
AXES = {
    "L": ((1.0, 0.0, 0.0), "R", "patient's left"),
    "P": ((0.0, 1.0, 0.0), "A", "posterior"),
    "S": ((0.0, 0.0, 1.0), "I", "superior"),
}


@dataclasses.dataclass
class Annotation:
    """Measured marks: ``px_per_mm`` at the scan's centre, the bar's length in mm (0: no bar), and
    (for the marker) per patient axis its screen direction, see :func:`screen_axes`."""

    width: int
    height: int
    px_per_mm: float
    bar_mm: float = 0.0
    axes: dict = dataclasses.field(default_factory=dict)


def screen_axes(obj: Any, camera: Any) -> dict:
    """Per patient direction letter (L, P, S): (dx, dy, share, towards) on screen: the unit
    direction in the picture (x right, y up), how much of the axis lies in the picture plane
    (1: fully, 0: along the view) and whether it points towards the viewer (> 0) or away."""
    rot_obj = obj.matrix_world.to_3x3().normalized()
    to_cam = camera.matrix_world.to_3x3().normalized().inverted()  # camera: x right, y up, +z back
    out = {}
    for letter, (axis, _, _) in AXES.items():
        v = (to_cam @ (rot_obj @ Vector(axis))).normalized()
        share = math.hypot(v.x, v.y)
        out[letter] = (v.x / share if share > 1e-6 else 0.0, v.y / share if share > 1e-6 else 0.0, share, v.z)
    return out


def words(axes: dict) -> list[str]:
    """The directions for the panel, e.g. "patient's left: right", "superior: up",
    "posterior: away from you"."""
    out = []
    for letter, (dx, dy, share, towards) in axes.items():
        name = AXES[letter][2]
        if share < 0.7:
            where = "towards you" if towards > 0 else "away from you"
        elif abs(dx) >= abs(dy):
            where = "right" if dx > 0 else "left"
        else:
            where = "up" if dy > 0 else "down"
        out.append(f"{name}: {where}")
    return out


def plan(scene: Any, obj: Any, output: Any) -> Annotation | None:
    """The marks ``output`` asks for, measured for ``obj`` seen by the scene's camera (None: none)."""
    if not (output.scale_bar or output.orientation_marker):
        return None
    scene.view_layers[0].update()  # the camera was just moved: its matrix_world follows on update
    cam = scene.camera
    w, h = output.size
    lo, hi = world_bounds(obj, "tissue_bounds")
    centre = (lo + hi) / 2
    ten_mm = 10.0 * float(scan_info(obj).meta["scale"]) * obj.matrix_world.to_scale()[0]
    right = cam.matrix_world.to_3x3().normalized() @ Vector((1.0, 0.0, 0.0))
    a = world_to_camera_view(scene, cam, centre)
    b = world_to_camera_view(scene, cam, centre + right * ten_mm)
    ann = Annotation(w, h, abs(b.x - a.x) * w / 10.0)
    if output.scale_bar and ann.px_per_mm > 0:
        target = 0.2 * w / ann.px_per_mm  # about a fifth of the picture's width
        ann.bar_mm = float(min(BAR_STEPS_MM, key=lambda s: abs(math.log(s / target))))
    if output.orientation_marker:
        ann.axes = screen_axes(obj, cam)
    return ann


def draw(path: str, ann: Annotation | None) -> None:
    """Paint the marks onto the PNG at ``path`` (bottom left: the bar; bottom right: the marker).
    Its DPI is kept; the config note is added afterwards (``render.finish_png``)."""
    if ann is None:
        return
    with Image.open(path) as im:
        dpi = im.info.get("dpi")
        img = im.convert("RGBA")
    d = ImageDraw.Draw(img)
    size = max(10, round(min(ann.width, ann.height) / 40))
    font = ImageFont.load_default(size=size)
    ink, halo = (20, 20, 20, 255), (255, 255, 255, 255)
    pad = max(4, size)
    if ann.bar_mm:
        length = ann.bar_mm * ann.px_per_mm
        x0, y0, thick = pad, ann.height - pad - size // 2, max(2, size // 4)
        d.rectangle([x0 - 1, y0 - 1, x0 + length + 1, y0 + thick + 1], fill=halo)
        d.rectangle([x0, y0, x0 + length, y0 + thick], fill=ink)
        d.text((x0, y0 - 2), f"{ann.bar_mm:g} mm", fill=ink, font=font, anchor="ld", stroke_width=1, stroke_fill=halo)
    r = 2.5 * size
    cx, cy = ann.width - pad - r - size, ann.height - pad - r - size
    for letter, (dx, dy, share, _) in ann.axes.items():
        if share < 0.3:  # (nearly) along the view: no line to draw
            continue
        # each axis at its projected length, so axes that share a screen direction stay apart
        tip, tail = (cx + dx * r * share, cy - dy * r * share), (cx - dx * r * share, cy + dy * r * share)
        d.line([tail, tip], fill=ink, width=max(1, size // 6))
        for (px, py), label in ((tip, letter), (tail, AXES[letter][1])):
            d.text((px, py), label, fill=ink, font=font, anchor="mm", stroke_width=2, stroke_fill=halo)
    with replaced_atomically(path, ".png") as tmp:
        img.save(tmp, format="PNG", **({"dpi": dpi} if dpi else {}))
