# SPDX-License-Identifier: GPL-3.0-or-later
"""Whole-array numpy work shared among the processor's cores, a block of z slices per task: numpy lets go
of Python's GIL inside its loops, so the threads run at once (and a UI thread beside them keeps running);
and work that lets go of the GIL (a SimpleITK filter) run on a thread of its own beside the caller's."""

from __future__ import annotations

import os
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Callable

BLOCK_VOXELS = 1 << 20  # voxels per task: its temporaries stay small


def in_blocks(work: Callable[[int, int], object], n: int, slice_voxels: int, block_voxels: int = BLOCK_VOXELS) -> None:
    """``work(z0, z1)`` for blocks of z slices that cover ``0 .. n``, on up to four cores at once; the blocks
    must not write to the same elements. An exception in one is raised here."""
    step = max(1, block_voxels // max(1, slice_voxels))
    starts = range(0, n, step)
    workers = max(1, min(len(starts), os.cpu_count() or 1, 4))
    if workers == 1:
        for z in starts:
            work(z, min(n, z + step))
        return
    with ThreadPoolExecutor(workers) as pool:
        list(pool.map(lambda z: work(z, min(n, z + step)), starts))  # list: a block's exception is raised here


def in_background(work: Callable[..., object], *args: object) -> Future:
    """``work(*args)`` started on a thread of its own (a core the caller's single-threaded steps leave idle);
    ``.result()`` waits for it and raises its exception. Only for work that lets go of the GIL."""
    pool = ThreadPoolExecutor(1, thread_name_prefix="npr-anatomy-background")
    try:
        return pool.submit(work, *args)
    finally:
        pool.shutdown(wait=False)  # the thread ends with its work
