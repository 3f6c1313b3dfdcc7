# SPDX-License-Identifier: GPL-3.0-or-later
"""The warm ``bpy`` session of a batch worker: one job rendered, the scan object kept for the next.

The session stays warm across a worker's jobs: ``bpy`` is imported once, and the scan object (its
grids loaded, its material built) is kept while the next job renders the same scan with the same
import settings, so a job that changes only the view or the look re-renders without re-importing;
Cycles keeps its data between renders (persistent data). Each image is written under a temporary
name in the output folder, gets its content key in its metadata, and is renamed when complete: a
killed worker leaves only a hidden temporary, which the batch removes.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
import traceback

import bpy

from ..core import png_metadata as pngmeta
from ..core.errors import describe
from ..look import config_files as config
from ..look.illustration import Camera
from ..look.placement import modality_note
from ..outputs import render_outputs as outputs
from ..scene import scan_object
from ..volume import pipeline
from .plan import JOB_KEY, TEMP_PREFIX, Job, illustration

_session: dict = {"key": None, "obj": None, "setup": None}


def _scan_object(job: Job, ill: object, cache_dir: str | None, memory_limit: float) -> tuple:
    """(scene, scan object) for the job's scan, reused when the last job had the same scan."""
    key = (job.scan, job.labels, json.dumps(ill.import_settings.to_dict(), sort_keys=True))
    obj = _session["obj"]
    try:
        alive = obj is not None and obj.name in bpy.data.objects
    except ReferenceError:
        alive = False
    if _session["key"] == key and alive:
        return bpy.context.scene, obj, []
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _session.update(key=None, obj=None, setup=None)
    scene = bpy.context.scene
    prepared = pipeline.prepare_volume(job.scan, ill.import_settings, cache_dir, memory_limit=memory_limit,
                                       labels=job.labels)
    obj = scan_object.create_scan_object(prepared, scene.collection, look=ill.look, validated=True)
    scene.render.use_persistent_data = True
    _session.update(key=key, obj=obj)
    return scene, obj, list(prepared.warnings)


def _setup_key(ill) -> str:
    """Everything of an illustration the scene's setup depends on: all of it but the camera."""
    return config.dumps(config.to_dict(dataclasses.replace(ill, camera=Camera()), full=True))


def render_job(job: Job, overrides: dict, cache_dir: str | None = None, memory_limit: float = 0) -> dict:
    """Render one job; never raises: the result says ``done`` or ``failed`` with the error in words."""
    t0 = time.perf_counter()
    result = {"name": job.name, "scan": job.scan, "look": job.look, "view": job.view, "output": job.output,
              "key": job.key, "status": "failed", "seconds": 0.0, "error": "", "warnings": [], "pid": os.getpid()}
    tmp = os.path.join(os.path.dirname(job.output), f"{TEMP_PREFIX}{job.name}-{os.getpid()}.png")
    try:
        ill = illustration(job, overrides)
        scene, obj, result["warnings"] = _scan_object(job, ill, cache_dir, memory_limit)
        note = modality_note(ill.look, scan_object.scan_info(obj).meta, job.scan)
        result["warnings"] += [note] if note else []
        os.makedirs(os.path.dirname(job.output), exist_ok=True)
        setup = _setup_key(ill)
        # the same scan object set up for the same look and output: only the camera moves
        outputs.render_outputs(scene, obj, ill, tmp, reuse=_session.get("setup") == setup)
        _session["setup"] = setup
        pngmeta.add_text(tmp, JOB_KEY, job.key)
        os.replace(tmp, job.output)
        result["status"] = "done"
    except Exception as exc:   # noqa: BLE001 - a job's failure is its result, the batch goes on
        result["error"] = describe(exc)
        if os.environ.get("NPR_ANATOMY_DEBUG"):
            result["error"] += "\n" + traceback.format_exc()
        _session.update(key=None, obj=None, setup=None)   # start clean after a failure
        if os.path.exists(tmp):
            os.remove(tmp)
    result["seconds"] = round(time.perf_counter() - t0, 3)
    return result
