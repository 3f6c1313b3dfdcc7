# SPDX-License-Identifier: GPL-3.0-or-later
"""Batches: a plan of scans x looks x views rendered on warm worker processes or a Dask cluster (each job
through this API's [`import_scan`][npr_anatomy_addon.api.import_scan] and
[`render`][npr_anatomy_addon.api.render], in the worker's warm session)."""

from __future__ import annotations

import os
from typing import Any

from ..batch import plan as batch_plan
from ..batch import runner as batch_runner


def batch(
    plan: str | os.PathLike | batch_plan.Plan,
    *,
    output: str | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    cache_dir: str | None = None,
    memory_limit: float = 0.0,
    retries: int | None = None,
    progress: bool = False,
) -> dict:
    """Render a batch plan (scans x looks x views) on warm worker processes, or on a Dask cluster.

    Args:
        plan: a plan file (.toml, or .csv with scan,look,view columns) or a loaded plan.
        output: the folder for the images (default: the plan's).
        workers: local worker processes (default: the plan's, else one per CPU core).
        scheduler: a Dask scheduler's address (`tcp://host:8786`) or Client: run there instead.
        cache_dir: where the prepared grids are cached (default: the user's cache folder).
        memory_limit: most bytes one job's import may need (0: three quarters of the machine's memory).
        retries: times a failed job is tried again (default: the plan's, 1).
        progress: show a progress bar on the terminal.

    Returns:
        The summary: `results` (one per job: name, status, error, seconds...), `skipped`, `failed`,
            `seconds`, `workers`; a contact sheet and `summary.json` are in the output folder.

    Examples:
        ```python
        summary = api.batch("plans/heads.toml", workers=2)
        summary["failed"]     # 0
        ```
    """
    if not isinstance(plan, batch_plan.Plan):
        plan = batch_plan.load_plan(os.fspath(plan), output)
    if retries is not None:
        plan.retries = retries
    return batch_runner.run(
        plan, workers=workers, scheduler=scheduler, cache_dir=cache_dir, memory_limit=memory_limit, progress=progress
    )
