# SPDX-License-Identifier: GPL-3.0-or-later
"""Build OpenVDB grids from arrays in shared memory and write them to a .vdb file, in a process of its own.

``openvdb.write`` and ``copyFromArray`` hold Python's GIL for as long as they run (a second or more on a big
scan): run here, a separate Python, an import in Blender keeps its UI responsive. Started by
:class:`npr_anatomy_addon.volume.grid_writer.GridWriter` as ``python -I vdb_writer_process.py FOLDER...`` (where
numpy and the ``openvdb`` module are) when the import starts; a plain script (no package imports: it loads
``vdb_grids.py`` beside it as a module of its own, for the grids' layout), so it runs under Blender's own
Python as well as a venv's. It loads its modules at once, before its first grid comes.

Stdin: messages, each 8 bytes (little-endian length) and a JSON object. A grid to build, as soon as the
importer has its final values: ``{"grid": {"name", "dtype", "shape", "half", "flip", "origin", "factor", "shm",
"offset", "strides", "free"}, "transform" (row-vector 4x4)}``: ``shm`` the name of the shared memory segment
that holds the grid's array (from byte ``offset`` on, with byte ``strides``: it may be a box of a bigger array;
``free``: the importer reads it no more, its rows' pages go as the grid is filled), ``origin`` and ``factor`` as
``vdb_grids.fill_grid`` takes them. The last message, the write: ``{"out", "metadata" {str: str}}``. Stdout:
``grid K FRACTION`` after each slab copied, ``done K`` when grid K (the K-th sent) no longer needs its segment
(the importer frees it). Writes ``out`` and exits 0, or exits non-zero with one line on stderr.
"""

import importlib.util
import json
import mmap
import os
import sys


def _attach(name):
    """The importer's shared memory segment ``name``, not tracked here: before Python 3.13 attaching
    registers it with a resource tracker of this process (one more process, and the segment removed when
    this one exits); the importer owns it."""
    from multiprocessing import resource_tracker, shared_memory

    if sys.version_info >= (3, 13):
        return shared_memory.SharedMemory(name=name, track=False)
    register = resource_tracker.register
    resource_tracker.register = lambda *args: None
    try:
        return shared_memory.SharedMemory(name=name)
    finally:
        resource_tracker.register = register


def _giver(seg, offset, row_bytes):
    """``give(rows)``: the shared memory of an array's rows 0..rows-1 (the array at byte ``offset`` of ``seg``,
    ``row_bytes`` a row) given back to the system, whole pages at a time, as the grid is filled from them: the
    segment shrinks while the grid grows (their sum, not both whole, is the import's peak). None where the
    system cannot (``MADV_REMOVE``: Linux). Written by hand: ``SharedMemory`` has no public way to free part of
    a segment; its own ``mmap`` (``_mmap``) does."""
    mm = getattr(seg, "_mmap", None)
    if mm is None or not hasattr(mmap, "MADV_REMOVE"):
        return None
    page = mmap.PAGESIZE
    done = [-(-offset // page) * page]  # the first whole page of the array

    def give(rows):
        end = (offset + rows * row_bytes) // page * page
        if end > done[0]:
            mm.madvise(mmap.MADV_REMOVE, done[0], end - done[0])
            done[0] = end

    return give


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
    """``vdb_grids.py`` of this folder, loaded without its package (which would import bpy)."""
    path = os.path.join(os.path.dirname(__file__), "vdb_grids.py")
    spec = importlib.util.spec_from_file_location("npr_anatomy_vdb", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(stream, paths, report=sys.stdout):
    for p in reversed(paths):
        sys.path.insert(0, p)
    import numpy as np  # from the paths the importer passed (Blender's or the venv's), put first above

    vdb = _vdb_module()
    ovdb = vdb.openvdb_module()
    grids = []
    while True:
        job = json.loads(bytes(_read(stream, int.from_bytes(_read(stream, 8), "little"))))
        if "grid" not in job:
            break
        spec, k = job["grid"], len(grids)
        shape, dtype = tuple(spec["shape"]), np.dtype(spec["dtype"])
        g = vdb.new_grid(
            spec["name"],
            len(shape) == 4,
            dtype.kind in "iu",
            ovdb.createLinearTransform(job["transform"]),
            bool(spec["flip"]),
            bool(spec["half"]),
        )
        seg, offset = _attach(spec["shm"]), int(spec.get("offset", 0))
        array = np.ndarray(shape, dtype=dtype, buffer=seg.buf, offset=offset, strides=spec.get("strides"))
        give = _giver(seg, offset, array.strides[0]) if spec.get("free") and len(array) else None

        def filled(f, k=k, n=len(array), give=give):  # after each slab: f = rows filled / n
            print(f"grid {k} {f:.3f}", file=report, flush=True)
            if give is not None:
                give(round(f * n))

        vdb.fill_grid(g, array, bool(spec["flip"]), tuple(spec["origin"]), spec["factor"], filled)
        del array
        seg.close()
        print(f"done {k}", file=report, flush=True)  # its memory can go before the next grid grows
        grids.append(g)
    ovdb.write(job["out"], grids=grids, metadata=job["metadata"])
    return 0


def _run(stream, paths) -> int:
    """:func:`main`'s exit status: 0, or after one line on stderr 3 (out of memory) or 2 (any other error)."""
    try:
        return main(stream, paths)
    except MemoryError:
        print("out of memory while building the grids", file=sys.stderr)
        return 3
    except Exception as e:  # one line for the importing process to report
        print(f"{type(e).__name__}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    status = _run(sys.stdin.buffer, sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # The file is complete and closed, and the importer waits for this exit: skip the interpreter's teardown
    # (freeing every grid object, OpenVDB's thread pool), 0.05-0.07 s on CThead, by exiting at once.
    os._exit(status)
