# SPDX-License-Identifier: GPL-3.0-or-later
"""Build OpenVDB grids from raw arrays and write them to a .vdb file, in a process of its own.

``openvdb.write`` holds Python's GIL for the whole write (seconds on a 512^3 scan) and the grids
hold as much memory again as the arrays: run here, a separate Python, the importing process keeps
Blender's UI responsive and frees its arrays first. Started by :func:`npr_anatomy_addon.vdb.write_vdb`
as ``python -I vdb_writer.py FOLDER...`` (where numpy and the ``openvdb`` module are), fed on stdin; a plain
script (no package imports), so it runs under Blender's own Python as well as a venv's. It loads its
modules at once, before the job comes.

Stdin: 8 bytes (little-endian length), the job as JSON -- ``{"out", "transform" (row-vector 4x4),
"metadata" {str: str}, "slab", "grids": [{"name", "dtype", "shape", "half", "flip", "offset"}]}`` --
then each grid's array raw, C order, one after the other. Writes ``out`` and exits 0, or exits non-zero
with one line on stderr.
"""

import json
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


def main(stream, paths):
    for p in reversed(paths):
        sys.path.insert(0, p)
    import numpy as np
    import openvdb as vdb

    head = _read(stream, 8)
    job = json.loads(bytes(_read(stream, int.from_bytes(head, "little"))))
    xform = vdb.createLinearTransform(job["transform"])
    grids = []
    specs = job["grids"]
    for spec in specs:
        shape, dtype = tuple(spec["shape"]), np.dtype(spec["dtype"])
        vec = len(shape) == 4
        ints = dtype.kind in "iu"
        g = (vdb.Vec3SGrid if vec else vdb.Int32Grid if ints else vdb.FloatGrid)()
        g.name = spec["name"]
        g.transform = xform
        g.saveFloatAsHalf = bool(spec["half"])
        if spec["flip"]:
            g["npr_flip"] = True
        tol = (0.0, 0.0, 0.0) if vec else 0 if ints else 0.0
        offset, n, slab = int(spec["offset"]), shape[0], int(job["slab"])
        per_slice = int(np.prod(shape[1:])) * dtype.itemsize
        for z0 in range(0, n, slab):   # a slab at a time: only the grids are whole in memory
            z1 = min(n, z0 + slab)
            buf = np.frombuffer(_read(stream, (z1 - z0) * per_slice), dtype=dtype).reshape((z1 - z0,) + shape[1:])
            arr = np.ascontiguousarray(buf[::-1] if spec["flip"] else buf, dtype=np.int32 if ints else np.float32)
            start = -(z1 - 1 + offset) if spec["flip"] else z0 + offset
            g.copyFromArray(arr, ijk=(start, offset, offset), tolerance=tol)
        grids.append(g)
    vdb.write(job["out"], grids=grids, metadata=job["metadata"])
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
