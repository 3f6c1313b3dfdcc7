# SPDX-License-Identifier: GPL-3.0-or-later
"""Scans in: a bundled sample's path, a scan prepared (read and gridded, no Blender data touched) and added
to a scene as a scan object, or both at once."""

from __future__ import annotations

import os
from typing import Callable

import bpy

from ..core.errors import NprAnatomyError
from ..io.import_settings import ImportSettings
from ..io.samples import SAMPLES
from ..look import brain_focus
from ..look.model import Look
from ..scene import scan_object
from ..volume import pipeline
from ..volume.normalise import Progress


def sample_path(name: str = "CT_HEAD_SMALL") -> str:
    """The path of a scan bundled with the add-on.

    Args:
        name: `"CT_HEAD_SMALL"` (64x64x93, quick) or `"CT_HEAD"`.

    Examples:
        ```python
        obj = api.import_scan(api.sample_path())
        ```
    """
    if name not in SAMPLES:
        raise NprAnatomyError(f"sample {name!r}: expected one of {', '.join(sorted(SAMPLES))}")
    return SAMPLES[name].path


def prepare_scan(
    path: str | os.PathLike,
    settings: ImportSettings | None = None,
    *,
    labels: str | os.PathLike = "",
    label_names: str | os.PathLike = "",
    cache_dir: str | None = None,
    memory_limit: float = 0.0,
    progress: Progress | Callable[[float, str], None] | None = None,
    responsive: bool = False,
) -> pipeline.PreparedVolume:
    """Read a scan and write its grids to the cache (or find them there): the slow part of an import.

    It touches no Blender data, so it may run on a thread beside Blender's UI (the panel's import
    does); [`add_scan`][npr_anatomy_addon.api.add_scan] then makes the object, on the main thread.

    Args:
        path: the scan: NRRD, MetaImage, NIfTI, ... or a folder of DICOM slices.
        settings: how it becomes a volume (orientation, intensity window, 3D filter, scale); default
            `ImportSettings()` (the file's own axes and the modality it declares).
        labels: a segmentation of the same scan (a label map file or a folder of masks), for label looks.
        label_names: the label map's names file (default: the JSON beside it).
        cache_dir: where the prepared grids are cached (default: the user's cache folder).
        memory_limit: most bytes the import may need (0: three quarters of this machine's memory).
        progress: called with (fraction, message) as the import goes; or a `Progress`, which can
            also cancel it (its `cancel()`, from another thread, raises `Cancelled` here).
        responsive: write the grids in a child process (for a thread beside a UI that must stay
            responsive); off, in this process.

    Returns:
        The prepared volume: its grid file, metadata and `warnings` (NaN values replaced, ...).
    """
    if progress is not None and not isinstance(progress, Progress):
        progress = Progress(progress)
    return pipeline.prepare_volume(
        os.fspath(path),
        settings or ImportSettings(),
        cache_dir,
        progress,
        memory_limit=memory_limit,
        labels=os.fspath(labels) if labels else "",
        label_names=os.fspath(label_names) if label_names else "",
        responsive=responsive,
    )


def add_scan(
    prepared: pipeline.PreparedVolume,
    *,
    look: Look | None = None,
    collection: bpy.types.Collection | None = None,
    validated: bool = False,
) -> bpy.types.Object:
    """The scan object of a prepared volume, linked into `collection` (default: the current scene's).

    Args:
        prepared: what [`prepare_scan`][npr_anatomy_addon.api.prepare_scan] returned.
        look: the look its material starts with (default: `Look()`, focus + context).
        collection: where the object goes.
        validated: `look` was validated where it entered (a config file just loaded): not again.

    Returns:
        The scan object (a volume object with the NPR material).
    """
    collection = collection or bpy.context.scene.collection
    return scan_object.create_scan_object(prepared, collection, look=look, validated=validated)


def import_scan(
    path: str | os.PathLike,
    settings: ImportSettings | None = None,
    *,
    labels: str | os.PathLike = "",
    look: Look | None = None,
    scene: bpy.types.Scene | None = None,
    cache_dir: str | None = None,
    memory_limit: float = 0.0,
    progress: Callable[[float, str], None] | None = None,
    warnings: list | None = None,
    validated: bool = False,
) -> bpy.types.Object:
    """Import a scan (a file or a DICOM folder) as a scan object linked into `scene`.

    [`prepare_scan`][npr_anatomy_addon.api.prepare_scan], then
    [`add_scan`][npr_anatomy_addon.api.add_scan].

    Args:
        path: the scan: NRRD, MetaImage, NIfTI, ... or a folder of DICOM slices.
        settings: how it becomes a volume (orientation, intensity window, 3D filter, scale); default
            `ImportSettings()` (the file's own axes and the modality it declares).
        labels: a segmentation of the same scan (a label map file or a folder of masks), for label looks.
        look: the look its material starts with (default: `Look()`, focus + context).
        scene: where the object goes (default: the current scene).
        cache_dir: where the prepared grids are cached (default: the user's cache folder).
        memory_limit: most bytes the import may need (0: three quarters of this machine's memory).
        progress: called with (fraction, message) as the import goes.
        warnings: a list to append the import's warnings to (NaN values replaced, ...).
        validated: `look` was validated where it entered (a config file just loaded): not again.

    Returns:
        The scan object (a volume object with the NPR material).

    Examples:
        ```python
        obj = api.import_scan("scans/head.nrrd", api.ImportSettings(orientation="LPI"))
        ```
    """
    settings = brain_focus.import_settings(look, settings or ImportSettings())  # a brain look asks for the mask
    prepared = prepare_scan(
        path, settings, labels=labels, cache_dir=cache_dir, memory_limit=memory_limit, progress=progress
    )
    if warnings is not None:
        warnings.extend(prepared.warnings)
    scene = scene or bpy.context.scene
    return add_scan(prepared, look=look, collection=scene.collection, validated=validated)
