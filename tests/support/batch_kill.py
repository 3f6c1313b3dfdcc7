# SPDX-License-Identifier: GPL-3.0-or-later
"""A batch runner that dies like a killed worker: on the first try of the job named in the marker file's
folder it exits the process mid-job, after the render has started writing (a temporary image exists).
Used by tests/test_batch.py through the runner argument of ``batch.run`` (spawned workers import it)."""

from __future__ import annotations

import os

from npr_anatomy_addon.batch import worker as batch_worker
from npr_anatomy_addon.batch.plan import TEMP_PREFIX

MARKER = "kill-marker"


def run(job: dict, overrides: dict, cache_dir: str | None = None, memory_limit: float = 0) -> dict:
    folder = os.path.dirname(job["output"])
    marker = os.path.join(folder, MARKER)
    if job["name"].endswith("-left") and not os.path.exists(marker):
        with open(marker, "w") as fh:
            fh.write(job["name"])
        with open(os.path.join(folder, f"{TEMP_PREFIX}{job['name']}-{os.getpid()}.png"), "wb") as fh:
            fh.write(b"\x89PNG half an image")  # what a render cut short leaves
        os._exit(9)
    return batch_worker.run_job(job, overrides, cache_dir, memory_limit)
