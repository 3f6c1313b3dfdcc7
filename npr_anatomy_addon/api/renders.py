# SPDX-License-Identifier: GPL-3.0-or-later
"""Rendering a scan object: the PNG and every output its illustration asks for."""

from __future__ import annotations

import dataclasses
import os
from typing import Callable

import bpy

from ..look.illustration import Camera, Illustration, Output
from ..look.model import Look
from ..outputs import render_outputs
from ..render import engine
from .looks import illustration_of


def render(
    obj: bpy.types.Object,
    path: str | os.PathLike,
    illustration: Illustration | None = None,
    *,
    look: Look | None = None,
    camera: Camera | None = None,
    output: Output | None = None,
    size: tuple[int, int] | None = None,
    device: str | None = None,
    scene: bpy.types.Scene | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    reuse: bool = False,
) -> list[str]:
    """Render a scan object to `path` (a PNG), with every output its settings ask for.

    Args:
        obj: the scan object ([`import_scan`][npr_anatomy_addon.api.import_scan]); other objects of the
            scene are hidden meanwhile.
        path: the PNG to write (a turntable writes `<stem>_0001.png`...).
        illustration: all of it at once (as [`load_look`][npr_anatomy_addon.api.load_look] returns, or
            the command line makes); otherwise
            [`illustration_of`][npr_anatomy_addon.api.illustration_of] `obj` with `look`, `camera`,
            `output`.
        look: the look to render with (default: the object's).
        camera: the view (default: the object's).
        output: the output settings (default: the object's).
        size: (width, height) in pixels, over the output's.
        device: Cycles' `"CPU"` or `"GPU"` (default: Blender's setting).
        scene: the scene the object is in (default: the current scene).
        progress: called with (done, total, png path) after each image.
        reuse: the scene is already set up for this illustration but its camera (a batch's last job).

    Returns:
        The files written: the PNG, then the EXR, SVG and turntable frames when asked for.

    Examples:
        ```python
        api.render(obj, "head.png", camera=api.Camera(view="LEFT"), size=(256, 256))
        ```
    """
    ill = illustration or illustration_of(obj, look, camera, output)
    if size is not None:
        ill = dataclasses.replace(ill, output=dataclasses.replace(ill.output, size=list(size)).validate())
    scene = scene or bpy.context.scene
    if device:
        engine.use_device(scene, device)
    return render_outputs.render_outputs(
        scene, obj, ill, os.path.abspath(os.fspath(path)), progress=progress, reuse=reuse
    )
