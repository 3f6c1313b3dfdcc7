# SPDX-License-Identifier: GPL-3.0-or-later
"""A pytest plugin that appends each test phase's duration to the JSON-lines file ``$DURLOG`` as it
finishes, so a run stopped early still says where its time went:

    DURLOG=durations.jsonl .venv/bin/python -m pytest -p support.durlog tests/blender

Each line holds the phase's wall time (``s``) and the CPU time (user + system) spent since the previous
line, by the test process (``cpu``) and by its children that have ended (``cpu_children``: Blender
subprocesses, Inkscape, Chromium, Dask workers). CPU seconds are far less distorted than wall time by
other programs sharing the cores, so compare those between runs on a busy machine.

Under pytest-xdist (``-n 2``) each worker writes its own tests' lines (``worker``: ``gw0``, ``gw1``; empty
in a serial run), measured in its own process; the controller, which only relays the workers' reports,
writes nothing. Each line is one ``write`` to a file opened for appending, so the workers' lines do not
interleave.
"""

from __future__ import annotations

import json
import os
import resource
import time

_last: list[float] = []


def _cpu() -> tuple[float, float]:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, children.ru_utime + children.ru_stime


def pytest_collection_finish(session) -> None:
    _last[:] = _cpu()


def pytest_runtest_logreport(report) -> None:
    path = os.environ.get("DURLOG")
    if not path or getattr(report, "node", None) is not None:  # xdist's controller: a worker's report relayed
        return
    own, children = _cpu()
    before = tuple(_last) or (own, children)
    _last[:] = own, children
    line = json.dumps(
        {
            "id": report.nodeid,
            "when": report.when,
            "s": round(report.duration, 3),
            "cpu": round(own - before[0], 3),
            "cpu_children": round(children - before[1], 3),
            "outcome": report.outcome,
            "t": round(time.time(), 1),
            "worker": os.environ.get("PYTEST_XDIST_WORKER", ""),
        }
    )
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        os.write(fd, (line + "\n").encode())  # one write: lines from parallel workers stay whole
    finally:
        os.close(fd)


def summary(path: str, by: str = "module") -> list[tuple[str, float, float, float]]:
    """(module, test or worker, wall s, own CPU s, children's CPU s) from a ``$DURLOG`` file, the largest
    first. ``by``: ``module``, ``test`` or ``worker`` (an xdist worker's total; ``-`` in a serial run)."""
    totals: dict[str, list[float]] = {}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            r = json.loads(line)
            key = {"module": r["id"].split("::")[0], "worker": r.get("worker") or "-"}.get(by, r["id"])
            t = totals.setdefault(key, [0.0, 0.0, 0.0])
            t[0] += r["s"]
            t[1] += r.get("cpu", 0.0)
            t[2] += r.get("cpu_children", 0.0)
    return sorted(((k, *v) for k, v in totals.items()), key=lambda row: -(row[2] + row[3]))


if __name__ == "__main__":  # python tests/support/durlog.py FILE [test|worker]: the totals per module (test, worker)
    import sys

    by = sys.argv[2] if len(sys.argv) > 2 else "module"
    rows = summary(sys.argv[1], by)
    print(f"{'wall s':>8} {'CPU s':>8} {'own':>8} {'children':>8}  {by}")
    for key, wall, own, children in rows:
        print(f"{wall:8.1f} {own + children:8.1f} {own:8.1f} {children:8.1f}  {key}")
    wall, own, children = (sum(r[i] for r in rows) for i in (1, 2, 3))
    print(f"{wall:8.1f} {own + children:8.1f} {own:8.1f} {children:8.1f}  total")
