# SPDX-License-Identifier: GPL-3.0-or-later
"""Outputs made for compositing: multilayer EXR with per-level and depth layers, and turntables.

Volume shaders cannot write AOVs, and Blender's depth/normal passes are empty for volumes (5.0), so
the extra layers are **additional renders with material variants**, same scene, camera and seed:

- ``focus``: the focus level alone (level 0): its extinction x its level weight, the rest clear;
- ``context``: every other level: extinction x (1 - level-0 weight);
- ``level_NAME``: each level alone, extinction x its share (w0, (1 - w0) w1, ..., what is left);
  with two levels these are the focus and context images under the levels' names;
- ``depth``: the volume emits its camera distance instead of its colour; divided by the render's
  alpha this is the opacity-weighted mean distance along each ray (Blender units; 1e10 where empty,
  as Blender's own Z pass).

Since the two level variants split one extinction in two, their transmittances multiply to the
beauty's: ``1 - A_beauty = (1 - A_focus) (1 - A_context)`` per pixel, and the product over the
level layers likewise (what the tests check).
The layers go into one EXR file with Blender's multilayer channel names (``beauty.Combined.R`` ...,
``depth.Depth.Z``), which Blender's compositor and image editors read as layers, and the
illustration config in the header (``npr_anatomy_config``). Written with OpenImageIO, bundled with
Blender.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
from typing import Any, Callable

import bpy
import numpy as np

from . import compositor
from . import render as render_mod
from .files import replaced_atomically
from .pngmeta import CONFIG_KEY
from .siblings import nodes

NprMaterial = nodes("handle").NprMaterial

LAYERS = ("beauty", "focus", "context", "depth")
EMPTY_DEPTH = 1e10


def check_writable(path: str) -> str:
    """Fail early, before any work, when ``path`` cannot be written: OutputError naming the path or
    the nearest existing folder (folders that do not exist yet are created later)."""
    from .errors import OutputError

    if os.path.isdir(path):
        raise OutputError(f"{path}: is an existing folder; name the image file to write (e.g. {path.rstrip('/')}"
                          "/figure.png)")
    folder = os.path.dirname(os.path.abspath(path)) or "."
    probe = folder
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise OutputError(f"cannot write {path}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK):
        raise OutputError(f"cannot write {path}: folder {probe} is not writable")
    return path


def oiio_module():
    """Blender's bundled OpenImageIO (the bpy wheel ships it off sys.path)."""
    try:
        import OpenImageIO as oiio
    except ImportError:
        bpy.utils.expose_bundled_modules()
        import OpenImageIO as oiio
    return oiio


def _relink(tree, socket, new_socket, skip=None):
    for link in [lk for lk in tree.links if lk.from_socket == socket]:
        if link.to_node != skip:
            tree.links.new(new_socket, link.to_socket)


def variant_material(mat: bpy.types.Material, mode: str) -> bpy.types.Material:
    """A copy of the NPR material ``mat`` for an extra layer: "focus", "context", "level:I" (level I
    alone), "depth", "coverage:K" (levels 3K, 3K+1, 3K+2 as red, green and blue), "lines:K" (their
    contour lines so) or "distance:K" (their camera distance so)."""
    var = mat.copy()
    var.name = f"{mat.name} [{mode}]"
    h = NprMaterial(var)
    tree = h.tree
    if mode in ("focus", "context") or mode.startswith("level:"):
        ext = h.extinction
        mul = tree.nodes.new("ShaderNodeMath")
        mul.operation = "MULTIPLY"
        mul.name = "NPR Layer Extinction"
        if mode == "context":   # every level but the first: 1 - its membership
            share = _inverse(tree, _membership(tree, h, 0))
        else:
            share = _membership(tree, h, 0 if mode == "focus" else int(mode.split(":")[1]))
        if isinstance(share, float):
            mul.inputs[1].default_value = share
        else:
            tree.links.new(share, mul.inputs[1])
        _relink(tree, ext, mul.outputs[0])
        tree.links.new(ext, mul.inputs[0])
    elif mode.split(":")[0] in ("coverage", "lines", "distance"):
        # levels 3k..3k+2 emit red, green, blue (line art), the rest nothing: 1 (their coverage), their
        # contour weight (the level group's "Line" output) or their camera distance, in that channel
        kind, first = mode.split(":")[0], 3 * int(mode.split(":")[1])
        for i, node in enumerate(h.emissions()):
            for link in list(node.inputs["Color"].links):
                tree.links.remove(link)
            channel = i - first
            node.inputs["Color"].default_value = [float(kind == "coverage" and channel == c) for c in range(3)] + [1.0]
            if kind != "coverage" and 0 <= channel < 3:
                comb = tree.nodes.new("ShaderNodeCombineColor")
                tree.links.new(h.level(i).outputs["Line"] if kind == "lines" else h.view_distance, comb.inputs[channel])
                tree.links.new(comb.outputs[0], node.inputs["Color"])
    elif mode == "depth":
        comb = tree.nodes.new("ShaderNodeCombineColor")
        for i in range(3):
            tree.links.new(h.view_distance, comb.inputs[i])
        for node in h.emissions():
            tree.links.new(comb.outputs[0], node.inputs["Color"])
    else:
        raise ValueError(f"unknown layer {mode!r}")
    return var


def _math(tree: Any, op: str, a: Any, b: Any) -> Any:
    node = tree.nodes.new("ShaderNodeMath")
    node.operation = op
    for sock, v in zip(node.inputs, (a, b)):
        if isinstance(v, float):
            sock.default_value = v
        else:
            tree.links.new(v, sock)
    return node.outputs[0]


def _inverse(tree: Any, x: Any) -> Any:
    return 1.0 - x if isinstance(x, float) else _math(tree, "SUBTRACT", 1.0, x)


def _membership(tree: Any, h: Any, i: int) -> Any:
    """Level ``i``'s share of a sample, from the level weights: w0, (1 - w0) w1, ..., the last gets
    what is left. The shares of all levels sum to 1, so their layers' transmittances multiply to the
    beauty's. A float when it is a constant (one level)."""
    n = h.level_count
    share: Any = 1.0
    for j in range(min(i + 1, n - 1)):
        w = h.weight(j).outputs[0]
        factor = w if j == i else _inverse(tree, w)
        share = factor if isinstance(share, float) else _math(tree, "MULTIPLY", share, factor)
    return share


def _render_exr(scene, path, render=True):
    """Render (or, with ``render=False``, take the last render's result) as a float EXR; read it."""
    s = scene.render.image_settings
    saved = (s.file_format, s.color_mode, s.color_depth)
    s.file_format, s.color_mode, s.color_depth = "OPEN_EXR", "RGBA", "32"
    s.exr_codec = "ZIP"
    scene.render.use_stamp = False
    scene.render.filepath = path
    try:
        if render:
            bpy.ops.render.render(write_still=True, scene=scene.name)
        else:
            bpy.data.images["Render Result"].save_render(path, scene=scene)
    finally:
        s.file_format, s.color_mode, s.color_depth = saved
    return read_rgba(path)


def read_rgba(path: str) -> np.ndarray:
    """(h, w, 4) float32 of a single-layer EXR, top row first."""
    oiio = oiio_module()
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise OSError(f"cannot read {path}: {oiio.geterror()}")
    try:
        return np.asarray(inp.read_image("float"), dtype=np.float32)[..., :4]
    finally:
        inp.close()


def render_layers(scene: bpy.types.Scene, obj: bpy.types.Object, beauty_rendered: bool = False,
                  modes: tuple = ("focus", "context", "depth"), beauty: bool = True) -> dict:
    """Beauty and the ``modes`` layers (focus, context, depth: float, scene-linear, premultiplied)
    of ``obj`` as the scene is set up now, without the image-space stage (raw layers are what
    compositing wants). ``beauty_rendered``: the last render (still in Render Result) is the beauty:
    it is not rendered again; ``beauty=False``: no beauty layer at all (the line art's renders).
    Leaves the object's material and the scene as they were.

    The layers are data: rendered without denoising (a denoiser would blur depths and make the
    levels' layers no longer add up to the beauty), the beauty too, which is then rendered again
    when the last render was denoised."""
    mat = obj.data.materials[0]
    tmp = tempfile.mkdtemp(prefix="npr-anatomy-layers-")
    out = {}
    aux = [(vl, vl.use) for vl in compositor.aux_layers(scene)]
    compositing = scene.render.use_compositing
    denoising = scene.cycles.use_denoising
    denoised = denoising and scene.render.engine == "CYCLES"
    try:
        scene.render.use_compositing = False
        scene.cycles.use_denoising = False
        for vl, _ in aux:
            vl.use = False
        if beauty:
            out["beauty"] = _render_exr(scene, os.path.join(tmp, "beauty.exr"),
                                        render=not beauty_rendered or denoised)
        for mode in modes:
            var = variant_material(mat, mode)
            try:
                obj.data.materials[0] = var
                out[mode] = _render_exr(scene, os.path.join(tmp, f"{mode}.exr"))
            finally:
                obj.data.materials[0] = mat
                bpy.data.materials.remove(var)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        scene.render.use_compositing = compositing
        scene.cycles.use_denoising = denoising
        for vl, use in aux:
            vl.use = use
    if "depth" in out:
        rgba = out["depth"]
        alpha = rgba[..., 3]
        out["depth"] = np.where(alpha > 1e-4, rgba[..., 0] / np.maximum(alpha, 1e-4), EMPTY_DEPTH).astype(np.float32)
    return out


def write_multilayer_exr(path: str, layers: dict, note: str | None = None, dpi: float | None = None) -> str:
    """One EXR with Blender's multilayer channel names; ``note`` in the header as npr_anatomy_config."""
    oiio = oiio_module()
    h, w = layers["beauty"].shape[:2]
    names, planes = [], []
    order = [n for n in LAYERS if n in layers and n != "depth"] + sorted(n for n in layers if n.startswith("level_"))
    for layer in order + ["depth"]:
        img = layers[layer]
        if layer == "depth":
            names.append("depth.Depth.Z")
            planes.append(img)
        else:
            for c, ch in enumerate("RGBA"):
                names.append(f"{layer}.Combined.{ch}")
                planes.append(img[..., c])
    spec = oiio.ImageSpec(w, h, len(names), "float")
    spec.channelnames = tuple(names)
    spec.attribute("compression", "zip")
    spec.attribute("BlenderMultiChannel", "Blender V2.55.1 and newer")
    if note is not None:
        spec.attribute(CONFIG_KEY, note)
    if dpi:
        spec.attribute("XResolution", float(dpi))
        spec.attribute("YResolution", float(dpi))
        spec.attribute("ResolutionUnit", "in")
    with replaced_atomically(path, ".exr") as tmp:
        out = oiio.ImageOutput.create(tmp)
        if out is None or not out.open(tmp, spec):
            raise OSError(f"cannot write {path}: {oiio.geterror()}")
        try:
            if not out.write_image(np.ascontiguousarray(np.stack(planes, axis=-1), dtype=np.float32)):
                raise OSError(f"cannot write {path}: {out.geterror()}")
        finally:
            out.close()
    return path


def read_multilayer_exr(path: str) -> tuple[dict, dict]:
    """Layers ``{name: array}`` (RGBA or, for depth, 2D) and header attributes of a file written by
    :func:`write_multilayer_exr` (or any EXR with layer.pass.channel names)."""
    oiio = oiio_module()
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise OSError(f"cannot read {path}: {oiio.geterror()}")
    try:
        spec = inp.spec()
        data = np.asarray(inp.read_image("float"), dtype=np.float32)
        header = {a.name: a.value for a in spec.extra_attribs}
        names = list(spec.channelnames)
    finally:
        inp.close()
    layers: dict = {}
    for layer in {n.split(".")[0] for n in names}:
        chans = [(i, n) for i, n in enumerate(names) if n.startswith(layer + ".")]
        if len(chans) == 1:
            layers[layer] = data[..., chans[0][0]]
        else:
            order = {n.rsplit(".", 1)[1]: i for i, n in chans}
            layers[layer] = np.stack([data[..., order[c]] for c in "RGBA" if c in order], axis=-1)
    return layers, header


def render_exr(scene: bpy.types.Scene, obj: bpy.types.Object, ill: Any, path: str,
               beauty_rendered: bool = False) -> str:
    """The multilayer EXR of an illustration (scene set up with ``render_mod.setup_illustration``)."""
    names = [lv.name for lv in ill.look.levels]
    if len(names) > 2:
        levels = tuple(f"level:{i}" for i in range(len(names)))
        layers = render_layers(scene, obj, beauty_rendered, ("context", "depth") + levels)
        for i, name in enumerate(names):
            layers[f"level_{name}"] = layers.pop(f"level:{i}")
        layers["focus"] = layers[f"level_{names[0]}"]
    else:   # focus and context are the levels: the same images under the levels' names, not rendered twice
        layers = render_layers(scene, obj, beauty_rendered)
        layers[f"level_{names[0]}"] = layers["focus"]
        if len(names) == 2:
            layers[f"level_{names[1]}"] = layers["context"]
    return write_multilayer_exr(path, layers, render_mod.illustration_note(ill), ill.output.dpi)


def turntable_frames(ill: Any) -> list:
    """The illustrations of a turntable: ``ill.output.turntable`` azimuths, a full turn from the
    config's camera."""
    n = ill.output.turntable
    out = []
    for k in range(n):
        az = (ill.camera.azimuth + 360.0 * k / n) % 360.0
        az = az - 360.0 if az > 180.0 else az
        out.append(dataclasses.replace(ill, camera=dataclasses.replace(ill.camera, azimuth=round(az, 6))))
    return out


def output_plan(ill: Any, png_path: str) -> list:
    """``[(illustration, png_path, exr_path or None)]``: one entry per image an illustration makes.

    A still writes ``png_path`` (and ``.exr`` beside it); a turntable writes ``<stem>_0001.png``...
    in the PNG's folder."""
    stem, _ = os.path.splitext(png_path)
    frames = turntable_frames(ill) if ill.output.turntable else [ill]
    plan = []
    for k, frame in enumerate(frames, 1):
        png = f"{stem}_{k:04d}.png" if ill.output.turntable else png_path
        plan.append((frame, png, os.path.splitext(png)[0] + ".exr" if ill.output.exr else None))
    return plan


def svg_path(png_path: str) -> str:
    return os.path.splitext(png_path)[0] + ".svg"


def preview_path(png_path: str) -> str:
    return os.path.splitext(png_path)[0] + "_turntable.gif"


def render_one(scene: bpy.types.Scene, obj: bpy.types.Object, ill: Any, png: str, exr: str | None = None,
               reuse: bool = False) -> list:
    render_mod.render_illustration(scene, obj, ill, png, reuse=reuse)
    if exr:
        # without an image-space stack the PNG's render is the beauty layer: not rendered twice (unless
        # it was rendered at a share of the size: PREVIEW, ``render_mod.render_scale``)
        look = ill.look
        full = render_mod.render_scale(look.render.quality, look, look.render.engine) == 1.0
        render_exr(scene, obj, ill, exr, beauty_rendered=full and not look.post.enabled)
    svg = None
    if ill.output.svg or ill.output.labels.enabled:
        from . import line_art

        svg = line_art.export_svg(scene, obj, ill, svg_path(png) if ill.output.svg else None, png)
        if ill.output.labels.enabled:   # the PNG was redrawn with its labels: its config note again
            render_mod.finish_png(png, render_mod.illustration_note(ill))
    return [p for p in (png, exr, svg) if p]


def write_preview(frames: list, path: str, background: Any = None, fps: float = 12.0) -> str:
    """An animated GIF of the turntable PNGs, over the background (white when transparent)."""
    from PIL import Image

    bg = tuple(int(round(c * 255)) for c in background) if background not in (None, "TRANSPARENT") else (255,) * 3
    images = []
    for f in frames:
        im = Image.open(f).convert("RGBA")
        base = Image.new("RGBA", im.size, (*bg, 255))
        images.append(Image.alpha_composite(base, im).convert("RGB").quantize(colors=255))
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0)
    return path


def render_outputs(scene: bpy.types.Scene, obj: bpy.types.Object, ill: Any, png_path: str,
                   progress: Callable | None = None, reuse: bool = False) -> list:
    """Everything ``ill.output`` asks for, with ``obj`` alone in the images (other objects of the
    scene are hidden while rendering); returns the files written. ``progress(done, total, path)``.

    A turntable's frames after the first only move the camera, with Cycles' persistent data on: the
    look is applied and the scene set up once. ``reuse``: the scene is already set up for ``ill``
    but for its camera (a batch's previous job), so the first frame reuses it too."""
    plan = output_plan(ill, png_path)
    written = []
    with render_mod.alone(scene, obj), render_mod.persistent_data(scene, len(plan) > 1):
        for k, (frame, png, exr) in enumerate(plan, 1):
            written += render_one(scene, obj, frame, png, exr, reuse=reuse or k > 1)
            if progress:
                progress(k, len(plan), png)
    if ill.output.turntable and ill.output.preview:
        written.append(write_preview([p for _, p, _ in plan], preview_path(png_path), ill.output.background))
    return written
