# SPDX-License-Identifier: GPL-3.0-or-later
"""Running a batch plan: warm local worker processes, or the workers of a Dask cluster.

``run(plan)`` skips the jobs whose image is already there with the same content key, removes what
killed workers left behind, runs the rest (each worker keeps its ``bpy`` session warm:
``batch_worker``), tries a failed job ``plan.retries`` times more (a worker that dies, e.g. killed,
counts as a failure of the jobs it was running), shows progress (``tqdm``), and writes a summary
(``summary.csv``, ``summary.json``) and a contact sheet (``contact_sheet.png``) into the output folder.

Local: ``concurrent.futures.ProcessPoolExecutor`` with the *spawn* start method (a fresh interpreter
per worker; ``bpy`` is never forked), at most one job in flight per worker; inside Blender's own
binary (``blender -b -P blender_cli.py -- batch``), which cannot start ``bpy`` interpreters, the jobs
run one after another in that one warm session. (A script that calls ``run`` puts the call under
``if __name__ == "__main__":``, as every user of *spawn* must: each worker imports the script.) Distributed: a
``distributed.Client`` on ``--scheduler tcp://HOST:PORT`` (``dask scheduler`` and ``dask worker
--nthreads 1`` on machines with the add-on and ``bpy``: ``requirements-batch.txt``); Dask's own
scheduling, nothing home-made.
"""

from __future__ import annotations

import contextlib
import csv
import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from PIL import Image
from tqdm import tqdm

from ..core import png_metadata as pngmeta
from ..core.files import replaced_atomically
from ..outputs.contact_sheet import contact_sheet
from . import plan as batch_plan
from . import worker as batch_worker
from .plan import Plan

SUMMARY_FIELDS = ("name", "status", "seconds", "output", "error", "scan", "look", "view", "attempts")


def prepare(plan: Plan) -> tuple[list, list]:
    """(jobs to run, jobs skipped because their image is there with the same key); keys are filled in.
    A look that cannot be read stops the batch here, before any worker starts (LookError naming it); a
    scan that cannot be read is left to its jobs, which fail with the reason."""
    todo, done = [], []
    for job in plan.jobs:
        ill = batch_plan.illustration(job, plan.overrides())
        try:
            job.key = batch_plan.content_key(job, ill)
        except OSError:
            job.key = ""  # unreadable scan: its jobs run, and fail in words
            todo.append(job)
            continue
        try:
            same = pngmeta.read_text(job.output).get(batch_plan.JOB_KEY) == job.key
        except (OSError, ValueError):
            same = False
        (done if same else todo).append(job)
    return todo, done


def remove_leftovers(folder: str) -> list:
    """Temporary images of killed workers (never a finished image)."""
    gone = []
    if os.path.isdir(folder):
        for name in os.listdir(folder):
            if name.startswith((batch_plan.TEMP_PREFIX, ".npr-anatomy-")):
                os.remove(os.path.join(folder, name))
                gone.append(name)
    return gone


def inside_blender() -> bool:
    """Running in Blender's own binary (``blender -b -P``), not the ``bpy`` module: its Python cannot
    start interpreters that import ``bpy``."""
    bpy = sys.modules.get("bpy")
    return bpy is not None and not getattr(bpy.app, "module", True)


def _failed(job: dict, error: str) -> dict:
    return {
        **{k: job.get(k, "") for k in ("name", "scan", "look", "view", "output", "key")},
        "status": "failed",
        "seconds": 0.0,
        "error": error,
        "warnings": [],
    }


def local_results(
    jobs: list, workers: int, args: tuple, retries: int, runner: Callable = batch_worker.run_job
) -> Iterator[dict]:
    """Run ``runner(job, *args)`` for each job dict on ``workers`` warm processes; yields final results
    (with ``attempts``). A dead worker fails the jobs in flight; the pool is started again for the rest."""
    pending = list(jobs)
    attempts: dict = {}
    if inside_blender():  # Blender's own binary cannot spawn bpy workers: one warm session, this one
        while pending:
            job = pending.pop(0)
            yield from _settle(job, runner(job, *args), attempts, retries, pending)
        return
    ctx = multiprocessing.get_context("spawn")
    with spawnable_path():
        yield from _pool_results(pending, attempts, workers, args, retries, runner, ctx)


@contextlib.contextmanager
def spawnable_path() -> Iterator[None]:
    """A spawned worker starts with this process's ``sys.path``; once ``bpy`` is imported that holds
    Blender's script folders, whose pure-Python ``bpy`` package would shadow the ``bpy`` module in the
    worker. They are left out while workers start (and put back after)."""
    bpy = sys.modules.get("bpy")
    saved = list(sys.path)
    if bpy is not None and hasattr(bpy, "utils"):
        inside = os.path.abspath(bpy.utils.system_resource("SCRIPTS")) + os.sep
        sys.path[:] = [p for p in sys.path if not os.path.abspath(p or ".").startswith(inside)]
    try:
        yield
    finally:
        sys.path[:] = saved


def _pool_results(
    pending: list, attempts: dict, workers: int, args: tuple, retries: int, runner: Callable, ctx: Any
) -> Iterator[dict]:
    while pending:
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=batch_worker.quiet) as pool:
            running: dict = {}
            broken = False
            while (pending or running) and not broken:
                while pending and len(running) < workers:
                    job = pending.pop(0)
                    running[pool.submit(runner, job, *args)] = job
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in finished:
                    job = running.pop(fut)
                    try:
                        res = fut.result()
                    except Exception as exc:  # noqa: BLE001 - BrokenProcessPool: a worker died
                        res, broken = _failed(job, f"the worker died ({exc.__class__.__name__}: {exc})"), True
                    yield from _settle(job, res, attempts, retries, pending)
            if broken:  # the other jobs in flight died with the pool
                for fut, job in running.items():
                    res = (
                        fut.result()
                        if fut.done() and not fut.exception()
                        else _failed(job, "the worker died (BrokenProcessPool)")
                    )
                    yield from _settle(job, res, attempts, retries, pending)


def _settle(job: dict, res: dict, attempts: dict, retries: int, pending: list) -> Iterator[dict]:
    attempts[job["name"]] = attempts.get(job["name"], 0) + 1
    if res["status"] != "done" and attempts[job["name"]] <= retries:
        pending.append(job)
        return
    yield {**res, "attempts": attempts[job["name"]]}


def _cluster_error(exc: Exception) -> str:
    """A failed Dask task in words: the scheduler or a worker that cannot import the add-on says so."""
    if "different environments" in str(exc) or isinstance(exc, ModuleNotFoundError):
        return (
            "the Dask scheduler or a worker cannot import the add-on: install it into the Python they run "
            "(with bpy and requirements-batch.txt): pip install -e . in the checkout, or pip install ."
        )
    return f"the worker failed ({exc.__class__.__name__}: {exc})"


def dask_results(
    jobs: list, scheduler: Any, args: tuple, retries: int, runner: Callable = batch_worker.run_job
) -> Iterator[dict]:
    """The same on a Dask cluster: ``scheduler`` is an address (``tcp://host:8786``) or a Client/cluster."""
    from distributed import Client, as_completed  # optional (requirements-batch.txt): only for a cluster

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        attempts: dict = {}
        futures = {client.submit(runner, job, *args, pure=False): job for job in jobs}
        queue = as_completed(futures)
        for fut in queue:
            job = futures.pop(fut)
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and the like
                res = _failed(job, _cluster_error(exc))
            pending: list = []
            yield from _settle(job, res, attempts, retries, pending)
            for again in pending:
                new = client.submit(runner, again, *args, pure=False)
                futures[new] = again
                queue.add(new)
    finally:
        if client is not scheduler:
            client.close()


def run(
    plan: Plan,
    workers: int | None = None,
    scheduler: Any = None,
    cache_dir: str | None = None,
    memory_limit: float = 0,
    progress: bool = True,
    runner: Callable = batch_worker.run_job,
) -> dict:
    """Run a plan; returns the summary ``{"results": [...], "skipped": n, "failed": n, "seconds": s}``."""
    t0 = time.perf_counter()
    os.makedirs(plan.output, exist_ok=True)
    remove_leftovers(plan.output)
    todo, skipped = prepare(plan)
    workers = min(workers or plan.workers or os.cpu_count() or 1, max(1, len(todo)))
    args = (plan.overrides(), cache_dir, memory_limit)
    jobs = [j.to_dict() for j in todo]
    results = [{**j.to_dict(), "status": "skipped", "seconds": 0.0, "error": "", "attempts": 0} for j in skipped]
    stream = (
        dask_results(jobs, scheduler, args, plan.retries, runner)
        if scheduler is not None
        else local_results(jobs, workers, args, plan.retries, runner)
    )
    bar = _bar(len(plan.jobs), len(skipped), progress)
    for res in stream:
        results.append(res)
        if bar is not None:
            bar.update(1)
            bar.set_postfix(failed=sum(r["status"] == "failed" for r in results), refresh=False)
    if bar is not None:
        bar.close()
    remove_leftovers(plan.output)
    order = {j.name: i for i, j in enumerate(plan.jobs)}
    results.sort(key=lambda r: order.get(r["name"], 0))
    summary = {
        "results": results,
        "skipped": len(skipped),
        "failed": sum(r["status"] == "failed" for r in results),
        "seconds": round(time.perf_counter() - t0, 2),
        "workers": "dask" if scheduler is not None else workers,
    }
    write_summary(plan.output, summary)
    return summary


def _bar(total: int, initial: int, show: bool) -> Any:
    if not show:
        return None
    return tqdm(total=total, initial=initial, unit="image", desc="batch", dynamic_ncols=True)


def write_summary(folder: str, summary: dict) -> None:
    rows = summary["results"]
    with replaced_atomically(os.path.join(folder, "summary.json"), ".json") as tmp, open(tmp, "w") as fh:
        json.dump(summary, fh, indent=1)
    with (
        replaced_atomically(os.path.join(folder, "summary.csv"), ".csv") as tmp,
        open(tmp, "w", newline="", encoding="utf-8") as fh,
    ):
        w = csv.DictWriter(fh, SUMMARY_FIELDS, extrasaction="ignore")
        w.writeheader()
        w.writerows({**r, "error": r.get("error", "").splitlines()[0] if r.get("error") else ""} for r in rows)
    images = [
        (r["name"], r["output"]) for r in rows if r["status"] in ("done", "skipped") and os.path.isfile(r["output"])
    ]
    if images:
        with Image.open(images[0][1]) as im:
            tile = min(192, max(im.size))
        contact_sheet(images, os.path.join(folder, "contact_sheet.png"), tile, min(6, len(images)))
