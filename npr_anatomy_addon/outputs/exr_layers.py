# SPDX-License-Identifier: GPL-3.0-or-later
"""Outputs made for compositing: multilayer EXR with per-level and depth layers.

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

import os
import shutil
import tempfile
from typing import Any

import bpy
import numpy as np

from ..core.files import replaced_atomically
from ..core.png_metadata import CONFIG_KEY
from ..render import eevee
from ..render import engine as render_mod
from ..scene import compositor
from ..siblings import handle

LAYERS = ("beauty", "focus", "context", "depth")
EMPTY_DEPTH = 1e10


def oiio_module():
    """Blender's bundled OpenImageIO (the bpy wheel ships it off sys.path)."""
    try:
        import OpenImageIO as oiio  # inside Blender: on sys.path once Blender runs
    except ImportError:
        bpy.utils.expose_bundled_modules()
        import OpenImageIO as oiio  # the bpy wheel: found after expose_bundled_modules
    return oiio


def _relink(tree, socket, new_socket, skip=None):
    for link in [lk for lk in tree.links if lk.from_socket == socket]:
        if link.to_node != skip:
            tree.links.new(new_socket, link.to_socket)


def variant_material(mat: bpy.types.Material, mode: str) -> bpy.types.Material:
    """A copy of the NPR material ``mat`` for an extra layer: "focus", "context", "level:I" (level I
    alone), "depth", or up to three channels of the line art's (``channel_mode``)."""
    var = mat.copy()
    var.name = f"{mat.name} [{mode}]"
    h = handle.NprMaterial(var)
    tree = h.tree
    if mode in ("focus", "context") or mode.startswith("level:"):
        ext = h.extinction
        mul = tree.nodes.new("ShaderNodeMath")
        mul.operation = "MULTIPLY"
        mul.name = "NPR Layer Extinction"
        if mode == "context":  # every level but the first: 1 - its membership
            share = _inverse(tree, _membership(tree, h, 0))
        else:
            share = _membership(tree, h, 0 if mode == "focus" else int(mode.split(":")[1]))
        if isinstance(share, float):
            mul.inputs[1].default_value = share
        else:
            tree.links.new(share, mul.inputs[1])
        _relink(tree, ext, mul.outputs[0])
        tree.links.new(ext, mul.inputs[0])
    elif mode.startswith("channels:"):
        _channels(tree, h, mode)
    elif mode == "depth":
        comb = tree.nodes.new("ShaderNodeCombineColor")
        for i in range(3):
            tree.links.new(h.view_distance, comb.inputs[i])
        for node in h.emissions():
            tree.links.new(comb.outputs[0], node.inputs["Color"])
    else:
        raise ValueError(f"unknown layer {mode!r}")
    return var


CHANNEL_KINDS = ("coverage", "lines", "distance")


def channel_mode(channels: list) -> str:
    """The variant of up to three line-art channels, red, green, blue in order: each a (kind, level),
    kind "coverage" (how much of a pixel the level covers), "lines" (its contour lines' weight) or
    "distance" (its camera distance). One render gives all three."""
    assert 1 <= len(channels) <= 3 and all(k in CHANNEL_KINDS for k, _ in channels), channels
    return "channels:" + ",".join(f"{kind}.{level}" for kind, level in channels)


def _channels(tree: Any, h: Any, mode: str) -> None:
    """Every level emits, in each channel given to it, 1 (its coverage), its contour weight (the level
    group's "Line" output) or its camera distance, and nothing in the others."""
    spec = [(kind, int(level)) for kind, level in (part.split(".") for part in mode.split(":", 1)[1].split(","))]
    for i, node in enumerate(h.emissions()):
        for link in list(node.inputs["Color"].links):
            tree.links.remove(link)
        mine = [(c, kind) for c, (kind, level) in enumerate(spec) if level == i]
        node.inputs["Color"].default_value = [float((c, "coverage") in mine) for c in range(3)] + [1.0]
        if all(kind == "coverage" for _, kind in mine):
            continue
        comb = tree.nodes.new("ShaderNodeCombineColor")
        for c, kind in mine:
            if kind == "coverage":
                comb.inputs[c].default_value = 1.0
            else:
                tree.links.new(h.level(i).outputs["Line"] if kind == "lines" else h.view_distance, comb.inputs[c])
        tree.links.new(comb.outputs[0], node.inputs["Color"])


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
            with eevee.fitted_range(scene):  # as the beauty's (render_to_file)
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


def render_layers(
    scene: bpy.types.Scene,
    obj: bpy.types.Object,
    beauty_rendered: bool = False,
    modes: tuple = ("focus", "context", "depth"),
    beauty: bool = True,
) -> dict:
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
            out["beauty"] = _render_exr(scene, os.path.join(tmp, "beauty.exr"), render=not beauty_rendered or denoised)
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


def render_exr(
    scene: bpy.types.Scene, obj: bpy.types.Object, ill: Any, path: str, beauty_rendered: bool = False
) -> str:
    """The multilayer EXR of an illustration (scene set up with ``render_mod.setup_illustration``)."""
    names = [lv.name for lv in ill.look.levels]
    if len(names) > 2:
        levels = tuple(f"level:{i}" for i in range(len(names)))
        layers = render_layers(scene, obj, beauty_rendered, ("context", "depth") + levels)
        for i, name in enumerate(names):
            layers[f"level_{name}"] = layers.pop(f"level:{i}")
        layers["focus"] = layers[f"level_{names[0]}"]
    else:  # focus and context are the levels: the same images under the levels' names, not rendered twice
        layers = render_layers(scene, obj, beauty_rendered)
        layers[f"level_{names[0]}"] = layers["focus"]
        if len(names) == 2:
            layers[f"level_{names[1]}"] = layers["context"]
    return write_multilayer_exr(path, layers, render_mod.illustration_note(ill), ill.output.dpi)
