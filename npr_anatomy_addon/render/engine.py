# SPDX-License-Identifier: GPL-3.0-or-later
"""Render settings for NPR volume rendering, backgrounds, and rendering an illustration to a PNG
that records how it was made."""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import bpy
from PIL import Image

from ..core import png_metadata as pngmeta
from ..core.errors import NprAnatomyError
from ..look import config_files as config
from ..look import image_refs
from ..look.illustration import Illustration
from ..outputs import marks
from ..scene import compositor
from ..scene.scan_object import apply_look, check_grid, scan_info
from ..volume import curvature
from . import eevee, framing

# Render quality presets: one table for both engines.
# Cycles: each the cheapest setting that reaches its image quality (PSNR against a converged render,
# over the pixels the scan covers) on the CT head, the hatched skull and a brain MRI: PREVIEW >= 30 dB,
# DRAFT >= 36 dB, FINAL >= 42 dB (bench/bench_quality.py; the docs have the figures). Samples (times the
# look's styles' sample factor), step (x voxel size), colour and alpha denoising (OpenImageDenoise, "" =
# none). Cycles' "scale": the share of the image's width and height rendered, the PNG then resampled to
# its full size (Lanczos): PREVIEW renders 0.65 x 0.65, 42% of the pixels (CT head 512²: 0.82 s and
# 31.3 dB against 1.7 s and 33.2 dB at full size, 0.71: 0.97 s and 31.8 dB, 0.6: 0.73 s and 30.7 dB).
# EEVEE: each the cheapest froxel grid whose picture is as close to Cycles FINAL as Cycles' own at that
# quality (bench/bench_eevee.py, docs/user/eevee.md): render (TAA) samples, the depth slices
# (volumetric samples) and the froxel tile (pixels); live work keeps to ``eevee.FROXEL_BUDGET``.
QUALITY = {
    "PREVIEW": {
        "samples": 1,
        "step": 1.5,
        "denoise": "FAST",
        "scale": 0.65,
        "eevee_taa": 8,
        "eevee_slices": 96,
        "eevee_tile": 1,
    },
    "DRAFT": {
        "samples": 3,
        "step": 1.25,
        "denoise": "FAST",
        "scale": 1.0,
        "eevee_taa": 16,
        "eevee_slices": 192,
        "eevee_tile": 1,
    },
    "FINAL": {
        "samples": 12,
        "step": 1.0,
        "denoise": "FAST",
        "scale": 1.0,
        "eevee_taa": 32,
        "eevee_slices": 256,
        "eevee_tile": 1,
    },
}


def cycles_samples(quality: str, look: Any = None) -> int:
    """The Cycles samples of ``quality`` for ``look``: the preset's times the look's sample factor
    (``Look.sample_factor``: its own ``render.sample_factor`` or its styles')."""
    n = QUALITY[quality]["samples"]
    return n if look is None else int(math.ceil(n * look.sample_factor() - 1e-9))


def cycles_step(quality: str, look: Any = None) -> float:
    """The ray-marching step (x voxel size) of ``quality`` for ``look``: the preset's, at most the
    look's ``render.max_step`` (thin surfaces, such as a brain MRI's gyri, lose contours to coarse steps),
    and at FINAL at most its ``render.final_step`` (the brain MRI's gyri, the soft edges of label levels:
    one-voxel steps draw them biased, half a voxel converged in depth; docs/user/eevee.md)."""
    step = QUALITY[quality]["step"]
    if look is None:
        return step
    if quality == "FINAL":
        step = min(step, float(look.render.final_step))
    return min(step, float(look.render.max_step))


def render_scale(quality: str, look: Any = None, engine: str = "CYCLES") -> float:
    """The share of the image's width and height that ``quality`` renders (``render_to_file`` resamples
    the PNG to its full size): the preset's in Cycles, 1 in EEVEE (not measured there) and for a look
    drawn in screen pixels (hatching, contours of a width in pixels, an image-space stack), whose
    strokes would grow with the resampling."""
    if engine != "CYCLES":
        return 1.0
    if look is not None and ("pixel_exact" in look.needs() or curvature.needed(look) or look.post.enabled):
        return 1.0
    return float(QUALITY[quality]["scale"])


def _colour_management(scene):
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.sequencer_colorspace_settings.name = "sRGB"


def configure_render(
    scene: bpy.types.Scene,
    obj: bpy.types.Object | None = None,
    quality: str = "FINAL",
    engine: str = "CYCLES",
    look: Any = None,
    froxel_budget: int = 0,
) -> bpy.types.Scene:
    """Render settings for NPR volume rendering, with step sizes tied to the scan's voxel size.

    EEVEE evaluates volumes per froxel: the quality's froxel grid, for the viewport as for renders
    (``eevee.configure``; ``live.configure_live`` keeps it within the live budget).
    Cycles denoises the colour where the quality (and ``look.render.denoise``) says so, and the
    compositor the alpha: a transparent film's tree is set up here, and ``setup_illustration`` sets
    it up again with the illustration's background. The user's Cycles device is left as it is.
    """
    q = QUALITY[quality]
    scene.render.engine = "CYCLES" if engine == "CYCLES" else "BLENDER_EEVEE"
    _colour_management(scene)
    c = scene.cycles  # the device (CPU or GPU) is the user's choice: left as it is
    c.samples = cycles_samples(quality, look)
    c.use_adaptive_sampling = False  # measured: no gain on these volumes
    c.sampling_pattern = "TABULATED_SOBOL"
    set_denoising(scene, q["denoise"] if look is None or look.render.denoise else "")
    c.volume_biased = True  # ray marching: 5-8x faster and far less noisy than null scattering
    step = cycles_step(quality, look)
    c.volume_step_rate = step
    c.volume_bounces = 0
    c.max_bounces = 0
    c.transparent_max_bounces = 8
    c.seed = 0
    if obj is not None:
        info = scan_info(obj)
        obj.data.render.step_size = info.voxel_size
        c.volume_max_steps = int(min(4096, max(256, max(info.size) * 1.8 / step)))
    eevee.configure(scene, q, look, quality, froxel_budget)
    if look is None or not look.post.enabled:
        # the alpha's denoising (compositor) follows the colour's; a stack's tree is set up with its
        # background by compositor.setup_post (setup_illustration)
        compositor.setup_post(scene, look, "TRANSPARENT")
    return scene


def set_denoising(scene: bpy.types.Scene, quality: str) -> None:
    """Cycles' OpenImageDenoise on the colour alone, of ``quality`` (HIGH, BALANCED, FAST; "" = off):
    albedo and normal passes cost more than they gain on volumes (bench/bench_quality.py)."""
    c = scene.cycles
    c.use_denoising = bool(quality)
    if quality:
        c.denoiser = "OPENIMAGEDENOISE"
        c.denoising_input_passes = "RGB"
        c.denoising_prefilter = "NONE"
        c.denoising_quality = quality


# Object types that never hide a scan in a render: they are kept when a scan is rendered alone.
_KEPT_TYPES = {"CAMERA", "LIGHT", "EMPTY", "LIGHT_PROBE", "SPEAKER", "ARMATURE", "LATTICE"}


def isolate(scene: bpy.types.Scene, obj: bpy.types.Object) -> list:
    """Hide every other renderable object of ``scene`` from renders (the startup cube, other scans)
    so ``obj`` renders alone; returns the names hidden, for :func:`restore`."""
    hidden = []
    for other in scene.objects:
        if other != obj and other.type not in _KEPT_TYPES and not other.hide_render:
            other.hide_render = True
            hidden.append(other.name)
    return hidden


def show_hidden(hidden: list) -> None:
    """Undo :func:`isolate` (objects removed meanwhile are skipped)."""
    for name in hidden:
        other = bpy.data.objects.get(name)
        if other is not None:
            other.hide_render = False


@contextmanager
def alone(scene: bpy.types.Scene, obj: bpy.types.Object) -> Iterator[None]:
    """Render ``obj`` without the scene's other objects; everything is as it was afterwards."""
    hidden = isolate(scene, obj)
    try:
        yield
    finally:
        show_hidden(hidden)


GPU_BACKENDS = ("OPTIX", "CUDA", "HIP", "METAL", "ONEAPI")


def use_device(scene: bpy.types.Scene, device: str) -> str:
    """Render Cycles on the CPU, or on the GPU: the first back end in ``GPU_BACKENDS`` that has a
    device (all its devices are used). Returns what was chosen; NprAnatomyError if no GPU is there."""
    if device == "CPU":
        scene.cycles.device = "CPU"
        return "CPU"
    prefs = bpy.context.preferences.addons["cycles"].preferences
    for backend in GPU_BACKENDS:
        try:
            prefs.compute_device_type = backend
        except TypeError:  # not built into this Blender
            continue
        prefs.get_devices()
        found = [d for d in prefs.devices if d.type == backend]
        if found:
            for d in prefs.devices:
                d.use = d.type == backend
            scene.cycles.device = "GPU"
            return backend
    raise NprAnatomyError(
        "--device GPU: Cycles finds no GPU on this machine (OptiX, CUDA, HIP, Metal, oneAPI); "
        "render on the CPU (--device CPU)"
    )


@contextmanager
def persistent_data(scene: bpy.types.Scene, on: bool = True) -> Iterator[None]:
    """Cycles keeps the scene's data (grids, shaders, BVH) between the renders inside (frames of one
    illustration); the setting is as it was afterwards, which frees that memory unless it was on."""
    was = scene.render.use_persistent_data
    scene.render.use_persistent_data = was or on
    try:
        yield
    finally:
        scene.render.use_persistent_data = was


def set_background(scene: bpy.types.Scene, background: Any) -> None:
    """ "TRANSPARENT" (film transparency, for compositing) or an (r, g, b) colour, exact in the image."""
    if background == "TRANSPARENT":
        scene.render.film_transparent = True
        return
    scene.render.film_transparent = False
    world = scene.world or bpy.data.worlds.new("NPR Anatomy Background")
    scene.world = world
    tree = world.node_tree
    if tree is None:
        world.use_nodes = True
        tree = world.node_tree
    bg = next((n for n in tree.nodes if n.type == "BACKGROUND"), None) or tree.nodes.new("ShaderNodeBackground")
    out = next((n for n in tree.nodes if n.type == "OUTPUT_WORLD"), None) or tree.nodes.new("ShaderNodeOutputWorld")
    tree.links.new(bg.outputs[0], out.inputs["Surface"])
    bg.inputs["Color"].default_value = (*background, 1.0)
    bg.inputs["Strength"].default_value = 1.0


def png_settings(scene: bpy.types.Scene) -> None:
    """RGBA 8-bit PNG output, no stamp burnt into the picture."""
    scene.render.use_stamp = False
    s = scene.render.image_settings
    s.file_format, s.color_mode, s.color_depth = "PNG", "RGBA", "8"


def finish_png(path: str, note: str | None) -> str:
    """After Blender wrote a PNG: record ``note`` (the config it was made from) in its metadata."""
    if note is not None:
        pngmeta.add_text(path, pngmeta.CONFIG_KEY, note)
    return path


def render_to_file(scene: bpy.types.Scene, path: str, note: str | None = None, scale: float = 1.0) -> str:
    """Render the scene's camera to an RGBA PNG at ``path`` (folders are created).

    ``note`` goes into the PNG's metadata (a compressed text chunk "npr_anatomy_config", e.g. the
    config the image was made from). Size and print resolution are the scene's (``setup_illustration``).
    ``scale`` < 1 (``render_scale``: PREVIEW) renders that share of the width and height and resamples
    the PNG to the full size; the scene's resolution percentage is 100 again afterwards.
    """
    png_settings(scene)
    r = scene.render
    r.resolution_percentage = max(1, min(100, round(100 * scale)))
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    r.filepath = path
    try:
        with eevee.fitted_range(scene):  # EEVEE's slices over the scan as this camera sees it
            bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        r.resolution_percentage = 100
    if scale < 1.0:
        _to_full_size(path, (r.resolution_x, r.resolution_y))
    return finish_png(path, note)


def _to_full_size(path: str, size: tuple) -> None:
    """A PNG rendered at a share of ``size``, resampled to it (Lanczos, on premultiplied colour: Pillow
    resamples RGBA premultiplied, so no dark fringe), keeping its print resolution."""
    with Image.open(path) as im:
        im.load()
    if im.size == tuple(size):
        return
    dpi = im.info.get("dpi")
    im.resize(tuple(size), Image.Resampling.LANCZOS).save(path, **({"dpi": dpi} if dpi else {}))


def illustration_note(ill: Any) -> str:
    """The config text an image records: how it was made (the config as applied, with its scan, every
    setting written out, so it does not depend on this version's defaults). The scan, label map and image
    paths are file names only unless ``output.record_scan_path``: a shared image does not reveal folders."""
    if not ill.output.record_scan_path:
        ill = copy.deepcopy(ill)
        ill.scan = os.path.basename(ill.scan.rstrip("/\\"))
        ill.labels = os.path.basename(ill.labels.rstrip("/\\"))
        image_refs.names_only(ill.look)
    return config.dumps(config.to_dict(ill, full=True))


def setup_illustration(scene: bpy.types.Scene, obj: bpy.types.Object, ill: Illustration) -> bpy.types.Scene:
    """Render settings, background, image-space stack and camera of an
    :class:`~.illustration.Illustration` for ``obj``."""
    check_grid(obj)
    look = ill.look
    scene.render.resolution_x, scene.render.resolution_y = ill.output.size
    scene.render.resolution_percentage = 100
    configure_render(scene, obj, look.render.quality, look.render.engine, look)
    set_background(scene, ill.output.background)
    compositor.setup_post(scene, look, ill.output.background)
    framing.frame_illustration(scene, obj, ill)
    r = scene.render
    r.ppm_factor, r.ppm_base = ill.output.dpi / 0.0254, 1.0
    return scene


def render_illustration(scene: bpy.types.Scene, obj: bpy.types.Object, ill: Any, path: str, reuse: bool = False) -> str:
    """Apply ``ill``'s look to ``obj`` (validated where the illustration came in: a config file or
    the panel), set up the scene for it and render an RGBA PNG to ``path`` that records the
    illustration in its metadata. The panel, the CLI and scripts all come here.

    ``reuse``: the scene was just set up for an illustration that differs from ``ill`` only in its
    camera (a turntable's next frame, a batch's next view): only the camera moves, so nothing is
    rebuilt and Cycles' persistent data keeps the grids and shaders."""
    if reuse:
        framing.frame_illustration(scene, obj, ill)
    else:
        apply_look(obj, ill.look, validated=True)
        setup_illustration(scene, obj, ill)
    planned = marks.plan(scene, obj, ill.output)
    look = ill.look
    path = render_to_file(
        scene, os.path.abspath(path), scale=render_scale(look.render.quality, look, look.render.engine)
    )
    marks.draw(path, planned)
    return finish_png(path, illustration_note(ill))
