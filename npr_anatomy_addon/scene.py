# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender side of the flow: volume object from a prepared .vdb, its material, camera and render settings.

Plain functions over ``bpy.data`` (no operator context), so operators, scripts and tests share them.
"""

from __future__ import annotations

import json
import math
import os

import bpy
from mathutils import Matrix, Vector

from . import shader_nodes
from .errors import ScanError
from .look import Look

META_KEY = "npr_anatomy"          # JSON of the import metadata, on the volume datablock
CAMERA_NAME = "NPR Anatomy Camera"

# Render quality presets: Cycles samples, step factor (x voxel size), EEVEE volumetric samples/tile.
QUALITY = {
    "DRAFT": {"samples": 4, "step": 2.0, "eevee_samples": 32, "eevee_tile": "4"},
    "FINAL": {"samples": 32, "step": 1.0, "eevee_samples": 128, "eevee_tile": "2"},
}


def scan_meta(obj) -> dict:
    """The import metadata of a scan object (or {} for other objects)."""
    data = getattr(obj, "data", None)
    if not isinstance(data, bpy.types.Volume) or META_KEY not in data:
        return {}
    try:
        return json.loads(data[META_KEY])
    except (TypeError, ValueError):
        return {}


def _blend_relative(path: str) -> str:
    """A ``//`` path when the .blend is saved and the file is on the same drive, else absolute."""
    if bpy.data.filepath:
        try:
            return bpy.path.relpath(path)
        except ValueError:  # other drive (Windows)
            pass
    return path


def create_scan_object(prepared, collection=None, name: str | None = None, look: Look | None = None):
    """Make a volume object for a :class:`~.pipeline.PreparedVolume` and link it into ``collection``.

    Its material is the NPR material of ``look`` (default: :class:`~.look.Look`, focus + context).

    Loads the grids and checks that ``density``, ``normal`` and ``gradient`` are there; on any failure
    every datablock made here is removed again and ScanError is raised.
    """
    meta = prepared.meta
    name = name or meta.get("name", "Scan")
    collection = collection or bpy.context.scene.collection
    created = []
    try:
        vol = _new_volume(prepared, name)
        created.append(vol)
        look = (look or Look()).validate()
        mat = bpy.data.materials.new(f"{name} NPR")
        created.append(mat)
        shader_nodes.build_npr_material(mat.name, look, meta, material=mat)
        vol.materials.append(mat)

        obj = bpy.data.objects.new(name, vol)
        created.append(obj)
        collection.objects.link(obj)
    except BaseException:
        remove_datablocks(created)
        raise
    return obj


def _new_volume(prepared, name):
    meta = prepared.meta
    vol = bpy.data.volumes.new(name)
    try:
        vol.filepath = _blend_relative(prepared.vdb_path)
        vol.sequence_mode = "REPEAT"
        if not vol.grids.load():
            raise ScanError(prepared.vdb_path, f"Blender could not load the grids: {vol.grids.error_message}")
        names = {g.name for g in vol.grids}
        missing = {"density", "normal", "gradient"} - names
        if missing:
            raise ScanError(prepared.vdb_path, f"grid(s) {', '.join(sorted(missing))} missing from the file")
    except BaseException:
        bpy.data.volumes.remove(vol)
        raise
    vol[META_KEY] = json.dumps(meta)
    vol.render.space = "OBJECT"
    vol.render.step_size = float(meta["voxel_size"])
    vol.display.density = 0.5
    return vol


def replace_scan_data(obj, prepared, look: Look):
    """Re-import: the object gets a volume of ``prepared`` (other import settings), keeping its
    material, look, transform and name. The old volume datablock is removed if nothing else uses it."""
    old = obj.data
    vol = _new_volume(prepared, old.name)
    for mat in old.materials:
        vol.materials.append(mat)
    obj.data = vol
    if old.users == 0:
        bpy.data.volumes.remove(old)
    # the new grids may differ (a 3D filter added or dropped): rebuild the material for them
    shader_nodes.build_npr_material(vol.materials[0].name, look.validate(), prepared.meta, material=vol.materials[0])
    return obj


def apply_look(obj, look: Look, parts=None):
    """Apply a look to a scan object's material (values only; a changed style rebuilds its level).
    ``parts``: only what an edit touched (see ``shader_nodes.update_npr_material``)."""
    look.validate()
    mat = obj.data.materials[0]
    shader_nodes.update_npr_material(mat, look, scan_meta(obj), parts)
    return mat


def remove_datablocks(blocks):
    for block in reversed(blocks):
        if isinstance(block, bpy.types.Material):
            for g in [g for g in bpy.data.node_groups if g.get("npr_material") == block.name]:
                bpy.data.node_groups.remove(g)
        try:
            if isinstance(block, bpy.types.Object):
                bpy.data.objects.remove(block)
            elif isinstance(block, bpy.types.Volume):
                bpy.data.volumes.remove(block)
            elif isinstance(block, bpy.types.Material):
                bpy.data.materials.remove(block)
            elif isinstance(block, bpy.types.Camera):
                bpy.data.cameras.remove(block)
        except ReferenceError:
            pass


def world_bounds(obj, key: str = "bounds") -> tuple[Vector, Vector]:
    """World-space box of a scan object from its metadata (exact, unlike bound_box before evaluation).

    ``key``: "bounds" (the whole grid) or "tissue_bounds" (voxels above the air threshold).
    """
    meta = scan_meta(obj)
    lo, hi = meta.get(key) or meta["bounds"]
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


def frame_camera(scene, obj, view: str = "ANTERIOR", margin: float = 1.08, camera=None,
                 azimuth: float = 0.0, elevation: float = 0.0, zoom: float = 1.0):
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


def _look_rotation(forward: Vector, up: Vector) -> Matrix:
    f = forward.normalized()
    r = f.cross(up).normalized()
    u = r.cross(f)
    return Matrix((r, u, -f)).transposed()


def configure_render(scene, obj=None, quality: str = "FINAL", engine: str = "CYCLES", look: Look | None = None):
    """Render settings for NPR volume rendering, with step sizes tied to the scan's voxel size.

    EEVEE evaluates volumes per froxel (``volumetric_tile_size`` pixels): screen-space hatching
    needs tiles of 1 px (final) or 2 px (draft), so those are set whenever a level uses hatching.
    """
    q = QUALITY[quality]
    scene.render.engine = "CYCLES" if engine == "CYCLES" else "BLENDER_EEVEE"
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.sequencer_colorspace_settings.name = "sRGB"
    c = scene.cycles
    c.device = "CPU"
    c.samples = q["samples"]
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.volume_biased = True          # ray marching: 5-8x faster and far less noisy than null scattering
    c.volume_step_rate = q["step"]
    c.volume_bounces = 0
    c.max_bounces = 0
    c.transparent_max_bounces = 8
    c.seed = 0
    if obj is not None:
        meta = scan_meta(obj)
        obj.data.render.step_size = float(meta["voxel_size"])
        size = max(meta["size"]) * 1.8 / q["step"]
        c.volume_max_steps = int(min(4096, max(256, size)))
    e = scene.eevee
    e.volumetric_samples = q["eevee_samples"]
    e.volumetric_tile_size = q["eevee_tile"]
    if look is not None and any(lv.shading == "HATCHING" for lv in look.levels):
        e.volumetric_tile_size = "1" if quality == "FINAL" else "2"
    return scene


def set_background(scene, background):
    """"TRANSPARENT" (film transparency, for compositing) or an (r, g, b) colour, exact in the image."""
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


def render_to_file(scene, path: str, note: str | None = None):
    """Render the scene's camera to an RGBA PNG at ``path`` (folders are created).

    ``note`` goes into the PNG's metadata (an iTXt chunk "npr_anatomy_config", e.g. the config the
    image was made from). Size and print resolution are the scene's (``setup_illustration``).
    """
    scene.render.use_stamp = False          # never burn text into the picture
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "8"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True, scene=scene.name)
    if note is not None:
        from .pngmeta import CONFIG_KEY, add_text

        add_text(path, CONFIG_KEY, note)
    return path


def illustration_note(ill) -> str:
    """The config text an image records: how it was made (the config as applied, with its scan)."""
    from . import config

    return config.dumps(config.to_dict(ill))


def setup_illustration(scene, obj, ill):
    """Render settings, background, image-space stack and camera of an
    :class:`~.config.Illustration` for ``obj``."""
    look = ill.look
    scene.render.resolution_x, scene.render.resolution_y = ill.output.size
    scene.render.resolution_percentage = 100
    configure_render(scene, obj, look.render.quality, look.render.engine, look)
    set_background(scene, ill.output.background)
    setup_post(scene, look, ill.output.background)
    cam = ill.camera
    frame_camera(scene, obj, cam.view, azimuth=cam.azimuth, elevation=cam.elevation, zoom=cam.zoom)
    r = scene.render
    r.ppm_factor, r.ppm_base = ill.output.dpi / 0.0254, 1.0
    return scene


def render_illustration(scene, obj, ill, path):
    """Apply ``ill``'s look to ``obj``, set up the scene for it and render an RGBA PNG to ``path``
    that records the illustration in its metadata. The panel, the CLI and scripts all come here."""
    apply_look(obj, ill.look)
    setup_illustration(scene, obj, ill)
    return render_to_file(scene, os.path.abspath(path), note=illustration_note(ill))


AUX_FLAG = "npr_anatomy_aux"


def beauty_layer(scene):
    return next(vl for vl in scene.view_layers if not vl.get(AUX_FLAG))


def aux_layers(scene) -> list:
    return [vl for vl in scene.view_layers if vl.get(AUX_FLAG)]


def setup_post(scene, look: Look, background="TRANSPARENT"):
    """Set up (or remove) the image-space stage of ``look.post`` on ``scene``: the compositor tree
    and the auxiliary view layers it reads (focus mask, depth or normal image; each renders the same
    scene, its material switching on the view layer's ``npr_layer_mode``). Works for F12 in the UI
    and background renders, in Cycles and EEVEE; the viewport's live preview shows the beauty only.

    The stack needs alpha in every layer, so the film is transparent while it is on and a coloured
    background is composited at the end instead."""
    npr_nodes, post_nodes = shader_nodes.npr, shader_nodes.post
    post = look.post
    tree = scene.compositing_node_group
    ours = tree is not None and tree.get(post_nodes.TREE_KEY)
    if not post.enabled:
        for vl in aux_layers(scene):
            scene.view_layers.remove(vl)
        if ours:
            scene.compositing_node_group = None
            if tree.users == 0:
                bpy.data.node_groups.remove(tree)
        return None
    need = post.aux_modes()
    want = {}
    if "FOCUS_MASK" in need:
        want[post_nodes.FOCUS_LAYER] = npr_nodes.LAYER_MODES["FOCUS_MASK"]
    for mode in ("DEPTH", "NORMAL"):
        if mode in need:
            want[post_nodes.AUX_LAYER] = npr_nodes.LAYER_MODES[mode]
    for vl in aux_layers(scene):
        if vl.name not in want:
            scene.view_layers.remove(vl)
    beauty = beauty_layer(scene)
    beauty[npr_nodes.LAYER_MODE] = 0
    layers = {"BEAUTY": beauty.name}
    for name, mode in want.items():
        vl = scene.view_layers.get(name) or scene.view_layers.new(name)
        vl[AUX_FLAG] = 1
        vl[npr_nodes.LAYER_MODE] = mode
        vl.use = True
        # masks and depth need few samples: a quarter of the beauty's, 1 to 4 (DRAFT 1, FINAL 4;
        # Cycles only: EEVEE renders every view layer with the scene's samples)
        vl.samples = min(4, max(1, scene.cycles.samples // 4))
        layers["FOCUS_MASK" if name == post_nodes.FOCUS_LAYER else "AUX"] = name
    tree = post_nodes.build_post_tree("NPR Anatomy Post", post, background, layers, tree if ours else None)
    scene.compositing_node_group = tree
    scene.render.use_compositing = True
    scene.render.film_transparent = True
    return tree
