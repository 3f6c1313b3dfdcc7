# SPDX-License-Identifier: GPL-3.0-or-later
"""The .vdb writer child of a UI's import: each grid's array handed over in shared memory as soon as its values
are final, built there while this process computes the next, and written there.

``openvdb.write`` and ``copyFromArray`` hold Python's GIL for as long as they run (a second or more on a big
scan), so an import beside Blender's UI has them run in a separate Python, ``vdb_writer_process``. It is started
with the import (its modules load while the scan is read and filtered); the density goes to it while the
gradients are still being filtered (its grid is built meanwhile, as the in-process import builds it beside the
filter), the normals once finished; then the write. The arrays are computed into the shared memory the child
reads (:meth:`GridWriter.zeros`; others are copied in, a slab at a time); this process then only reads the
child's progress lines (blocking reads: no GIL held, no polling); cancelling kills it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from multiprocessing import shared_memory
from typing import Any, Callable

import numpy as np

from ..core.files import new_file_beside
from .vdb_grids import GRID_NAMES, file_metadata, grid_part, grid_parts, needs_flip, openvdb_module, vdb_transform_rows

COPY_BYTES = 8 << 20  # bytes copied into shared memory per step (the GIL is let go of between steps)


def writer_python() -> str | None:
    """The Python to run ``vdb_writer_process`` with: this one (Blender's bundled Python inside Blender,
    the venv's with the ``bpy`` module), unless ``sys.executable`` is not a Python."""
    exe = sys.executable or ""
    return exe if os.path.basename(exe).lower().startswith("python") and os.path.isfile(exe) else None


def start_process() -> Any:
    """A ``vdb_writer_process`` process waiting for its grids (None: no Python can be started)."""
    exe = writer_python()
    if exe is None:
        return None
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "vdb_writer_process.py")
    paths = [os.path.dirname(os.path.dirname(np.__file__)), os.path.dirname(openvdb_module().__file__)]
    try:
        return subprocess.Popen(
            [exe, "-I", "-B", "-S", script, *paths],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
    except OSError:
        return None


def stream_dtype(array: np.ndarray) -> np.dtype:
    """What an array travels to the writer as: half floats stay half (the grid is saved as half),
    other floats float32, ints int32."""
    if array.dtype == np.float16:
        return np.dtype(np.float16)
    return np.dtype(np.int32 if array.dtype.kind in "iu" else np.float32)


class GridWriter:
    """A writer child and the grids handed to it so far (:meth:`start`, then :meth:`send` per grid, :meth:`write`
    once; :meth:`stop` always)."""

    def __init__(self, proc: Any) -> None:
        self.proc = proc
        self.names: list[str] = []  # the grids sent, in order (the child's "grid K" is names[K])
        self.segments: list = []  # their shared memory, None once released
        self.made: list = []  # shared memory of :meth:`zeros`, not sent yet
        self.gone = False  # the child stopped reading: its exit status and message say why

    @classmethod
    def start(cls) -> GridWriter | None:
        """A writer whose child is starting now (None: none can be started; the grids are then written here)."""
        proc = start_process()
        return None if proc is None else cls(proc)

    def zeros(self, shape: tuple, dtype: Any) -> np.ndarray:
        """An array of zeros in shared memory of its own, for a grid's values to be computed into: :meth:`send`
        then hands the child that memory, or a part of it, without a copy. (New shared memory reads as zeros:
        POSIX's ftruncate and Windows' page-file mappings both promise it.)"""
        dtype = np.dtype(dtype)
        seg = shared_memory.SharedMemory(create=True, size=max(1, int(np.prod(shape)) * dtype.itemsize))
        self.made.append(seg)
        return np.ndarray(shape, dtype=dtype, buffer=seg.buf)

    def send(self, array: np.ndarray, spec: dict, flip: bool, rows: list, free: bool = False) -> None:
        """Tell the child to build grid ``spec["name"]`` from ``array`` (``vdb_grids.grid_part``'s part and spec):
        from the :meth:`zeros` memory it lies in, else from a copy of it in shared memory of its own (``rows``:
        the grids' transform, ``vdb_grids.vdb_transform_rows``). ``free``: this process reads that memory no
        more (the child gives its pages back as it fills the grid from them)."""
        dtype = stream_dtype(array)
        seg, offset = self._holding(array)
        strides = list(array.strides)  # of the part in the whole array (a box of it) or of its own copy
        if seg is None:
            seg, offset = shared_memory.SharedMemory(create=True, size=max(1, array.size * dtype.itemsize)), 0
            view = np.ndarray(array.shape, dtype=dtype, buffer=seg.buf)
            step = max(1, COPY_BYTES // max(1, view[0].nbytes))
            for z in range(0, array.shape[0], step):
                view[z : z + step] = array[z : z + step]
            strides = list(view.strides)
            del view
        self.segments.append(seg)
        self.names.append(spec["name"])
        shape = list(array.shape)
        grid = dict(
            spec, dtype=dtype.str, shape=shape, strides=strides, flip=flip, shm=seg.name, offset=offset, free=free
        )
        self._message({"grid": grid, "transform": rows})

    def _holding(self, array: np.ndarray) -> tuple:
        """``(segment, byte offset)`` of the :meth:`zeros` memory ``array`` (a part of such an array, its rows in
        order) lies in, if it has the type it travels as (the segment taken out of ``made``), or ``(None, 0)``."""
        if array.dtype != stream_dtype(array) or any(st < 0 for st in array.strides) or not array.size:
            return None, 0
        start = array.__array_interface__["data"][0]
        end = start + sum((n - 1) * st for n, st in zip(array.shape, array.strides)) + array.itemsize
        for k, seg in enumerate(self.made):
            base = np.frombuffer(seg.buf, np.uint8)
            offset = start - base.__array_interface__["data"][0]
            del base
            if 0 <= offset and offset + (end - start) <= seg.size:
                return self.made.pop(k), offset
        return None, 0

    def write(self, path: str, metadata: dict | Callable[[], dict] | None, progress: Any = None) -> None:
        """Tell the child to write the grids sent to ``path`` (atomically, with the user's umask) and wait for it,
        following its progress and freeing each grid's shared memory once built; cancelling kills it.
        ``metadata``: as ``vdb_grids.write_vdb`` takes it, called now (once the arrays are handed over)."""
        tmp = new_file_beside(path, ".vdb")  # the user's umask, as every file the add-on writes
        stop = None
        try:
            self._message({"out": tmp, "metadata": file_metadata(metadata)})
            self._close_stdin()
            if progress is not None:
                stop = progress.when_cancelled(self.proc.kill)
            self._follow(progress)
            self.proc.wait()
            if progress is not None:
                progress.check()
            err = self.proc.stderr.read().decode(errors="replace").strip().splitlines()
            if self.proc.returncode != 0:
                raise OSError(f"{path}: writing the grids failed: {err[-1] if err else f'exit {self.proc.returncode}'}")
            os.replace(tmp, path)
        except BaseException:
            self.stop()  # before its file goes
            if os.path.exists(tmp):
                os.remove(tmp)
            raise
        finally:
            if stop is not None:
                stop()

    def stop(self) -> None:
        """End the child if it still runs and free every segment still held."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            try:
                f.close()
            except OSError:
                pass
        self.segments.extend(self.made)  # never sent
        self.made = []
        self._release(range(len(self.segments)))

    def _message(self, job: dict) -> None:
        """One message to the child: 8 bytes (little-endian length), then the JSON."""
        if self.gone:
            return
        head = json.dumps(job).encode()
        try:
            self.proc.stdin.write(len(head).to_bytes(8, "little") + head)
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            self.gone = True

    def _close_stdin(self) -> None:
        try:
            self.proc.stdin.close()
        except (BrokenPipeError, OSError):
            pass

    def _follow(self, progress: Any) -> None:
        """Read the child's progress lines until it exits: ``grid K FRACTION`` after each slab, ``done K`` once
        grid K is built (its shared memory then goes)."""
        count = len(self.names)
        for line in self.proc.stdout:
            word, k, *rest = line.decode().split()
            if word == "done":
                self._release([int(k)])
            elif progress is not None:
                progress.update((int(k) + float(rest[0])) / (count + 1.0))

    def _release(self, which) -> None:
        for k in which:
            seg, self.segments[k] = self.segments[k], None
            if seg is not None:
                try:
                    seg.close()
                except BufferError:  # an array of this process still views it: its memory goes with that array
                    pass
                try:
                    seg.unlink()
                except FileNotFoundError:
                    pass


def send_final(
    writer: GridWriter, name: str, array: np.ndarray, box: tuple | None, index_to_object: np.ndarray
) -> None:
    """Hand grid ``name``'s final values ``array`` to ``writer`` now (the density, while the gradients are
    filtered); ``box``: the tissue's index box (``vdb_grids.grid_part``)."""
    part, spec = grid_part(name, array, box)
    writer.send(part, spec, needs_flip(index_to_object), vdb_transform_rows(index_to_object))


def write_in_child(writer: GridWriter, path: str, grids: Any, metadata: Any = None, progress: Any = None) -> str:
    """``vdb_grids.write_vdb`` for an import beside a UI: every grid of ``grids`` not yet sent goes to ``writer``
    (each array released once copied), then the child writes ``path``; returns the path."""
    flip, rows = needs_flip(grids.index_to_object), vdb_transform_rows(grids.index_to_object)
    parts = grid_parts(grids)
    for k, (array, spec) in enumerate(parts):
        if spec["name"] not in writer.names:  # the last reader of it here: the child may free it as it goes
            writer.send(array, spec, flip, rows, free=True)
        del array
        parts[k] = None
        setattr(grids, spec["name"], None)  # in shared memory now: its memory goes before the next grid's copy
    writer.write(os.fspath(path), metadata, progress)
    for n in GRID_NAMES:
        setattr(grids, n, None)
    if progress is not None:
        progress.update(1.0)
    return os.fspath(path)
