# SPDX-License-Identifier: GPL-3.0-or-later
"""The warm ``bpy`` session of a batch worker: one job rendered, the scan object kept for the next.

Each job goes through the scripting API (``api.import_scan``, ``api.render``), as a script's would.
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

from ..api.renders import render
from ..api.scans import import_scan
from ..core import png_metadata as pngmeta
from ..core.errors import describe
from ..look import brain_focus
from ..look import config_files as config
from ..look.illustration import Camera
from ..look.placement import modality_note
from ..scene import scan_object
from .plan import JOB_KEY, TEMP_PREFIX, Job, illustration

_session: dict = {"key": None, "obj": None, "setup": None}


def _scan_object(job: Job, ill: object, cache_dir: str | None, memory_limit: float) -> tuple:
    """(scene, scan object) for the job's scan, reused when the last job had the same scan."""
    settings = brain_focus.import_settings(ill.look, ill.import_settings)  # a brain look asks for the mask
    key = (job.scan, job.labels, json.dumps(settings.to_dict(), sort_keys=True))
    obj = _session["obj"]
    try:
        alive = obj is not None and obj.name in bpy.data.objects
    except ReferenceError:
        alive = False
    if _session["key"] == key and alive:
        return bpy.context.scene, obj, []
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _session.update(key=None, obj=None, setup=None)
    scene, warnings = bpy.context.scene, []
    obj = import_scan(
        job.scan,
        ill.import_settings,
        labels=job.labels,
        look=ill.look,
        scene=scene,
        cache_dir=cache_dir,
        memory_limit=memory_limit,
        warnings=warnings,
        validated=True,
    )
    scene.render.use_persistent_data = True
    _session.update(key=key, obj=obj)
    return scene, obj, warnings


def _setup_key(ill) -> str:
    """Everything of an illustration the scene's setup depends on: all of it but the camera."""
    return config.dumps(config.to_dict(dataclasses.replace(ill, camera=Camera()), full=True))


def render_job(job: Job, overrides: dict, cache_dir: str | None = None, memory_limit: float = 0) -> dict:
    """Render one job; never raises: the result says ``done`` or ``failed`` with the error in words."""
    t0 = time.perf_counter()
    result = {
        "name": job.name,
        "scan": job.scan,
        "look": job.look,
        "view": job.view,
        "output": job.output,
        "key": job.key,
        "status": "failed",
        "seconds": 0.0,
        "error": "",
        "warnings": [],
        "pid": os.getpid(),
    }
    tmp = os.path.join(os.path.dirname(job.output), f"{TEMP_PREFIX}{job.name}-{os.getpid()}.png")
    try:
        ill = illustration(job, overrides)
        scene, obj, result["warnings"] = _scan_object(job, ill, cache_dir, memory_limit)
        note = modality_note(ill.look, scan_object.scan_info(obj).meta, job.scan)
        result["warnings"] += [note] if note else []
        os.makedirs(os.path.dirname(job.output), exist_ok=True)
        setup = _setup_key(ill)
        # the same scan object set up for the same look and output: only the camera moves
        render(obj, tmp, ill, scene=scene, reuse=_session.get("setup") == setup)
        _session["setup"] = setup
        pngmeta.add_text(tmp, JOB_KEY, job.key)
        os.replace(tmp, job.output)
        result["status"] = "done"
    except Exception as exc:  # noqa: BLE001 - a job's failure is its result, the batch goes on
        result["error"] = describe(exc)
        if os.environ.get("NPR_ANATOMY_DEBUG"):
            result["error"] += "\n" + traceback.format_exc()
        _session.update(key=None, obj=None, setup=None)  # start clean after a failure
        if os.path.exists(tmp):
            os.remove(tmp)
    result["seconds"] = round(time.perf_counter() - t0, 3)
    return result
