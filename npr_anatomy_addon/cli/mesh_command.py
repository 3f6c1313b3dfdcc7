# SPDX-License-Identifier: GPL-3.0-or-later
"""``export-mesh``: the surfaces a look shows on a scan, as meshes in millimetres (``outputs.meshes``)."""

from __future__ import annotations

import argparse
import os
import time

from ..core import names
from ..core.errors import LookError, NprAnatomyError
from ..outputs import mesh_surfaces, meshes
from . import commands


def cmd_export_mesh(args: argparse.Namespace) -> int:
    """Each scan (``--scan``, else the config's own) imported, the look's surfaces written to ``--output``
    (a subfolder per scan when there are several)."""
    formats = mesh_surfaces.parse_formats(args.format) if args.format else mesh_surfaces.FORMATS
    faces = mesh_surfaces.check_faces(args.faces if args.faces is not None else mesh_surfaces.DEFAULT_FACES)
    jobs = commands.scan_jobs(args)
    scans = names.unique_stems([scan for _, _, scan, _ in jobs])
    folders = [args.output if len(jobs) == 1 else os.path.join(args.output, scans[scan]) for _, _, scan, _ in jobs]
    for folder in folders:  # before any import: a folder that cannot be written is said at once
        mesh_surfaces.check_folder(folder)
    written = []
    for (cfg, ill, scan, imp), folder in zip(jobs, folders):
        t = time.perf_counter()
        try:
            obj = commands.import_for(args, ill, scan, imp)
            job = meshes.MeshExport(obj, ill.look, folder, formats, faces)
        except LookError as exc:  # a look that does not fit this scan
            raise LookError(f"{cfg}: {exc}") from None
        print(f"{os.path.basename(scan.rstrip('/'))}: {len(job.surfaces)} surfaces -> {folder}", flush=True)
        job.run(lambda done, total, name: print(f"  [{done}/{total}] {name}", flush=True))
        if job.empty:
            print(f"note: no surface where the look shows {', '.join(job.empty)} (nothing written for it)")
        written += job.written
        print(f"wrote {len(job.written)} files in {time.perf_counter() - t:.1f} s", flush=True)
    if not written:
        raise NprAnatomyError(f"{args.configs[0]}: none of the look's surfaces holds a mesh: nothing written")
    return 0


COMMANDS = {"export-mesh": cmd_export_mesh}
