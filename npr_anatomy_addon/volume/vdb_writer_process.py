# SPDX-License-Identifier: GPL-3.0-or-later
"""Build OpenVDB grids from raw arrays and write them to a .vdb file, in a process of its own.

``openvdb.write`` holds Python's GIL for the whole write (seconds on a 512^3 scan) and the grids
hold as much memory again as the arrays: run here, a separate Python, the importing process keeps
Blender's UI responsive and frees its arrays first. Started by :func:`npr_anatomy_addon.volume.vdb_grids.write_vdb`
as ``python -I vdb_writer.py FOLDER...`` (where numpy and the ``openvdb`` module are), fed on stdin; a plain
script (no package imports: it loads ``vdb.py`` beside it as a module of its own, for the grids' layout), so
it runs under Blender's own Python as well as a venv's. It loads its modules at once, before the job comes.

Stdin: 8 bytes (little-endian length), the job as JSON -- ``{"out", "transform" (row-vector 4x4),
"metadata" {str: str}, "slab", "grids": [{"name", "dtype", "shape", "half", "flip", "offset"}]}`` --
then each grid's array raw, C order, one after the other. Writes ``out`` and exits 0, or exits non-zero
with one line on stderr.
"""

import importlib.util
import json
import os
import sys


def _read(stream, n):
    """Exactly ``n`` bytes of ``stream`` (EOFError if it ends first)."""
    buf = bytearray(n)
    view, got = memoryview(buf), 0
    while got < n:
        k = stream.readinto(view[got:])
        if not k:
            raise EOFError(f"the importer stopped sending after {got} of {n} bytes")
        got += k
    return buf


def _vdb_module():
    """``vdb.py`` of this folder, loaded without its package (which would import bpy)."""
    path = os.path.join(os.path.dirname(__file__), "vdb_grids.py")
    spec = importlib.util.spec_from_file_location("npr_anatomy_vdb", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(stream, paths):
    for p in reversed(paths):
        sys.path.insert(0, p)
    import numpy as np  # from the paths the importer passed (Blender's or the venv's), put first above

    vdb = _vdb_module()
    ovdb = vdb.openvdb_module()
    head = _read(stream, 8)
    job = json.loads(bytes(_read(stream, int.from_bytes(head, "little"))))
    xform = ovdb.createLinearTransform(job["transform"])
    grids = []
    for spec in job["grids"]:
        shape, dtype = tuple(spec["shape"]), np.dtype(spec["dtype"])
        g = vdb.new_grid(spec["name"], len(shape) == 4, dtype.kind in "iu", xform, bool(spec["flip"]),
                         bool(spec["half"]))
        offset, n, slab = int(spec["offset"]), shape[0], int(job["slab"])
        per_slice = int(np.prod(shape[1:])) * dtype.itemsize
        for z0 in range(0, n, slab):   # a slab at a time: only the grids are whole in memory
            z1 = min(n, z0 + slab)
            buf = np.frombuffer(_read(stream, (z1 - z0) * per_slice), dtype=dtype).reshape((z1 - z0,) + shape[1:])
            vdb.copy_slab(g, buf, z0, bool(spec["flip"]), offset)
        grids.append(g)
    ovdb.write(job["out"], grids=grids, metadata=job["metadata"])
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.stdin.buffer, sys.argv[1:]))
    except MemoryError:
        print("out of memory while building the grids", file=sys.stderr)
        sys.exit(3)
    except Exception as e:   # one line for the importing process to report
        print(f"{type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(2)
