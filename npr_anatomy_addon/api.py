# SPDX-License-Identifier: GPL-3.0-or-later
"""The scripting API: import a scan, load, apply and save looks, render, run a batch.

The command line, the panel's operators and the tests call these functions; a script calls the
same. They need Blender: the ``bpy`` module (``pip install bpy``) or Blender itself.

From a checkout, with the repository root on ``sys.path`` (``PYTHONPATH=/path/to/repo``)::

    from npr_anatomy_addon import api

    obj = api.import_scan(api.sample_path("CT_HEAD_SMALL"))
    ill = api.load_look("sample_configs/hatched_skull.toml")
    api.apply_look(obj, ill.look)
    api.render(obj, "/tmp/head.png", camera=ill.camera, size=(512, 512))
    api.save_look("/tmp/my_look.toml", obj)

Inside Blender, with the extension installed, the package lives under the extension's repository
(``bl_ext.<repository>.npr_anatomy``; ``<repository>`` is ``user_default`` for extensions installed
from disk, ``blender_org`` for the online platform)::

    import importlib
    api = importlib.import_module("bl_ext.user_default.npr_anatomy.npr_anatomy_addon.api")

Paths may be ``str`` or ``os.PathLike``; a bad scan, look or output path raises a subclass of
:class:`NprAnatomyError` whose message names the file and the problem (the scene is left as it was).
"""

from __future__ import annotations

import dataclasses
import json
import os
from typing import Any, Callable

import bpy

from .batch import plan as batch_plan
from .batch import runner as batch_runner
from .core.errors import NprAnatomyError
from .io.import_settings import ImportSettings
from .io.samples import SAMPLES
from .look import config_files
from .look.illustration import Camera, Illustration, Output
from .look.model import Look
from .outputs import meshes, render_outputs
from .render import engine
from .scene import scan_object
from .siblings import handle
from .ui import props
from .volume import pipeline

__all__ = [
    "Camera", "Illustration", "ImportSettings", "Look", "NprAnatomyError", "Output", "apply_look", "batch",
    "export_meshes", "illustration_of", "import_scan", "load_look", "look_of", "render", "sample_path", "save_look",
]


def sample_path(name: str = "CT_HEAD_SMALL") -> str:
    """The path of a scan bundled with the add-on: ``"CT_HEAD_SMALL"`` (64x64x93, quick) or ``"CT_HEAD"``.

    Example::

        obj = api.import_scan(api.sample_path())
    """
    if name not in SAMPLES:
        raise NprAnatomyError(f"sample {name!r}: expected one of {', '.join(sorted(SAMPLES))}")
    return SAMPLES[name].path


def import_scan(path: str | os.PathLike, settings: ImportSettings | None = None, *, labels: str = "",
                look: Look | None = None, scene: bpy.types.Scene | None = None, cache_dir: str | None = None,
                memory_limit: float = 0.0, progress: Callable[[float, str], None] | None = None,
                warnings: list | None = None, validated: bool = False) -> bpy.types.Object:
    """Import a scan (a file or a DICOM folder) as a scan object linked into ``scene``.

    Args:
        path: the scan: NRRD, MetaImage, NIfTI, ... or a folder of DICOM slices.
        settings: how it becomes a volume (orientation, intensity window, 3D filter, scale);
            default :class:`ImportSettings` (the file's own axes and the modality it declares).
        labels: a segmentation of the same scan (label map file or folder of masks), for label looks.
        look: the look its material starts with (default: :class:`Look`, focus + context).
        scene: where the object goes (default: the current scene).
        cache_dir: where the prepared grids are cached (default: the user's cache folder).
        memory_limit: most bytes the import may need (0: three quarters of this machine's memory).
        progress: called with (fraction, message) as the import goes.
        warnings: a list to append the import's warnings to (NaN values replaced, ...).
        validated: ``look`` was validated where it entered (a config file just loaded): not again.

    Returns:
        The scan object (a volume object with the NPR material).

    Example::

        obj = api.import_scan("scans/head.nrrd", api.ImportSettings(orientation="LPI"))
    """
    prepared = pipeline.prepare_volume(os.fspath(path), settings or ImportSettings(), cache_dir,
                                       pipeline.Progress(progress) if progress else None,
                                       memory_limit=memory_limit, labels=os.fspath(labels) if labels else "")
    if warnings is not None:
        warnings.extend(prepared.warnings)
    scene = scene or bpy.context.scene
    return scan_object.create_scan_object(prepared, scene.collection, look=look, validated=validated)


def load_look(path: str | os.PathLike, *, allow_outside: bool = False) -> Illustration:
    """Read a look file or illustration config (TOML): the look, camera and output it holds.

    ``allow_outside``: let the look name images outside its own folder (refused by default: a look
    file from elsewhere is untrusted input). Raises :class:`NprAnatomyError` naming the key that is wrong.

    Example::

        ill = api.load_look("sample_configs/toon_bone.toml")
        ill.look.levels[0].shading      # 'TOON'
    """
    return config_files.load(os.fspath(path), need_scan=False, allow_outside=allow_outside)


def look_of(obj: bpy.types.Object) -> Look:
    """The look a scan object shows: the panel's (with the add-on registered), else its material's."""
    if getattr(getattr(obj, props.ROOT, None), "initialized", False):
        return props.read_look(obj)
    mat = obj.data.materials[0] if obj.data.materials else None
    if mat is None or handle.LOOK_KEY not in mat:
        raise NprAnatomyError(f"{obj.name}: not a scan object of NPR Anatomy (no look on its material)")
    return Look.from_dict(json.loads(mat[handle.LOOK_KEY]))


def apply_look(obj: bpy.types.Object, look: Look | Illustration | str | os.PathLike) -> Look:
    """Give a scan object a look: a :class:`Look`, an :class:`Illustration` (its look), or a look file.

    The material follows (values set; a changed style rebuilds its level); with the add-on
    registered, the panel shows the new look too. Returns the look, validated.

    Example::

        look = api.Look()
        look.levels[0].shading = "HATCHING"
        api.apply_look(obj, look)
    """
    if isinstance(look, (str, os.PathLike)):
        look = load_look(look).look
    elif isinstance(look, Illustration):
        look = look.look
    look = look.copy().validate()
    if getattr(getattr(obj, props.ROOT, None), "initialized", False):
        props.store(obj, look)
    else:
        scan_object.apply_look(obj, look, validated=True)
    return look


def illustration_of(obj: bpy.types.Object, look: Look | None = None, camera: Camera | None = None,
                    output: Output | None = None) -> Illustration:
    """The illustration of a scan object: its scan and import settings, and ``look`` / ``camera`` /
    ``output`` (default: what the object has, or the defaults)."""
    if getattr(getattr(obj, props.ROOT, None), "initialized", False):
        ill = props.read_illustration(obj)
    else:
        info = scan_object.scan_info(obj)
        ill = Illustration(info.source, ImportSettings.from_dict(info.settings, "import"), look_of(obj), Camera(),
                           Output(), labels=info.label_sources.get("labels", ""))
    return dataclasses.replace(ill, look=look or ill.look, camera=camera or ill.camera, output=output or ill.output)


def render(obj: bpy.types.Object, path: str | os.PathLike, illustration: Illustration | None = None, *,
           look: Look | None = None, camera: Camera | None = None, output: Output | None = None,
           size: tuple[int, int] | None = None, device: str | None = None, scene: bpy.types.Scene | None = None,
           progress: Callable[[int, int, str], None] | None = None, reuse: bool = False) -> list[str]:
    """Render a scan object to ``path`` (a PNG), with every output its settings ask for.

    Args:
        obj: the scan object (:func:`import_scan`); other objects of the scene are hidden meanwhile.
        path: the PNG to write (a turntable writes ``<stem>_0001.png``...).
        illustration: all of it at once (as :func:`load_look` returns, or the command line makes);
            otherwise :func:`illustration_of` ``obj`` with ``look``, ``camera``, ``output``.
        size: (width, height) in pixels, over the output's.
        device: Cycles' ``"CPU"`` or ``"GPU"`` (default: Blender's setting).
        progress: called with (done, total, png path) after each image.
        reuse: the scene is already set up for this illustration but its camera (a batch's last job).

    Returns:
        The files written: the PNG, then the EXR, SVG and turntable frames when asked for.

    Example::

        api.render(obj, "head.png", camera=api.Camera(view="LEFT"), size=(256, 256))
    """
    ill = illustration or illustration_of(obj, look, camera, output)
    if size is not None:
        ill = dataclasses.replace(ill, output=dataclasses.replace(ill.output, size=list(size)).validate())
    scene = scene or bpy.context.scene
    if device:
        engine.use_device(scene, device)
    return render_outputs.render_outputs(scene, obj, ill, os.path.abspath(os.fspath(path)), progress=progress,
                                         reuse=reuse)


def export_meshes(obj: bpy.types.Object, folder: str | os.PathLike, look: Look | None = None, *,
                  formats: Any = ("glb", "stl", "obj"), faces: int = 50_000,
                  progress: Callable[[int, int, str], None] | None = None) -> list[str]:
    """Write each surface ``look`` (default: the object's) shows on a scan object as meshes in millimetres:
    per visible level (per visible label, for label levels) ``NAME.glb``, ``NAME.stl``, ``NAME.obj`` in
    ``folder`` (made if missing), smoothed and decimated to at most ``faces`` triangles each, in the scan
    object's world coordinates. The scene is left as it was. Returns the files written.

    Example::

        api.export_meshes(obj, "meshes", formats=("stl",), faces=20_000)
    """
    job = meshes.MeshExport(obj, look or look_of(obj), os.fspath(folder), formats, faces)
    return job.run(progress)


def save_look(path: str | os.PathLike, look: Look | Illustration | bpy.types.Object, *,
              camera: Camera | None = None, output: Output | None = None) -> str:
    """Write a look file (TOML) that applies to any scan: a :class:`Look`, an :class:`Illustration`,
    or a scan object's current look, camera and output. Returns the path written.

    Example::

        api.save_look("my_look.toml", obj)
    """
    if isinstance(look, bpy.types.Object):
        ill = illustration_of(look, camera=camera, output=output)
    elif isinstance(look, Illustration):
        ill = dataclasses.replace(look, camera=camera or look.camera, output=output or look.output)
    else:
        ill = Illustration("", ImportSettings(), look, camera or Camera(), output or Output())
    return config_files.save(dataclasses.replace(ill, scan="", import_settings=ImportSettings()),
                             os.fspath(path))


def batch(plan: str | os.PathLike | batch_plan.Plan, *, output: str | None = None, workers: int | None = None,
          scheduler: Any = None, cache_dir: str | None = None, memory_limit: float = 0.0,
          retries: int | None = None, progress: bool = False) -> dict:
    """Render a batch plan (scans x looks x views) on warm worker processes, or on a Dask cluster.

    Args:
        plan: a plan file (.toml, or .csv with scan,look,view columns) or a loaded plan.
        output: the folder for the images (default: the plan's).
        workers: local worker processes (default: the plan's, else one per CPU core).
        scheduler: a Dask scheduler's address (``tcp://host:8786``) or Client: run there instead.
        retries: times a failed job is tried again (default: the plan's, 1).

    Returns:
        The summary: ``results`` (one per job: name, status, error, seconds...), ``skipped``,
        ``failed``, ``seconds``, ``workers``; a contact sheet and ``summary.json`` are in the output folder.

    Example::

        summary = api.batch("plans/heads.toml", workers=2)
        summary["failed"]     # 0
    """
    if not isinstance(plan, batch_plan.Plan):
        plan = batch_plan.load_plan(os.fspath(plan), output)
    if retries is not None:
        plan.retries = retries
    return batch_runner.run(plan, workers=workers, scheduler=scheduler, cache_dir=cache_dir,
                            memory_limit=memory_limit, progress=progress)
