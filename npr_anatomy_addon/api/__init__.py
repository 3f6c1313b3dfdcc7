# SPDX-License-Identifier: GPL-3.0-or-later
"""The scripting API: import a scan, load, apply and save looks, render, write meshes, run a batch (needs `bpy`)."""

from ..core.errors import NprAnatomyError
from ..io.import_settings import ImportSettings
from ..look.illustration import Camera, Illustration, Output
from ..look.model import Look
from ..volume.normalise import Progress
from .batches import batch
from .looks import apply_look, illustration_of, load_look, look_of, save_look
from .meshes import export_meshes
from .renders import render
from .scans import add_scan, import_scan, prepare_scan, sample_path

# in the order a script uses them (the reference page lists them so)
__all__ = [
    "sample_path",
    "import_scan",
    "prepare_scan",
    "add_scan",
    "load_look",
    "apply_look",
    "look_of",
    "illustration_of",
    "save_look",
    "render",
    "export_meshes",
    "batch",
    "Look",
    "ImportSettings",
    "Camera",
    "Output",
    "Illustration",
    "Progress",
    "NprAnatomyError",
]
