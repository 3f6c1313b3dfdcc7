# SPDX-License-Identifier: GPL-3.0-or-later
"""One batch job: what a local worker process or a Dask worker runs (``run_job``, picklable: plain
dicts in and out). The job renders in the worker's warm ``bpy`` session (``session``), imported when
the first job runs, not when the task is unpickled: with ``bpy`` imported at unpickling, a Dask
worker process never returned its first result (measured with the batch tests' LocalCluster).
"""

from __future__ import annotations

import os

from .plan import Job


def quiet() -> None:
    """A local worker's start: Blender's per-frame render log would scroll over the progress bar, and
    everything a job has to say comes back in its result."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)


def run_job(job: dict, overrides: dict, cache_dir: str | None = None, memory_limit: float = 0) -> dict:
    """The picklable entry point (plain dicts in and out) for process pools and Dask."""
    # bpy (through the session) when the job runs: not while Dask unpickles the task (see above)
    from . import session

    return session.render_job(Job(**job), overrides, cache_dir, memory_limit)
