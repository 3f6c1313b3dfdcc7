# SPDX-License-Identifier: GPL-3.0-or-later
"""A pytest plugin that appends each test phase's duration to the JSON-lines file ``$DURLOG`` as it
finishes, so a run stopped early still says where its time went:

    DURLOG=durations.jsonl .venv/bin/python -m pytest -p support.durlog tests/blender

Each line holds the phase's wall time (``s``) and the CPU time (user + system) spent since the previous
line, by the test process (``cpu``) and by its children that have ended (``cpu_children``: Blender
subprocesses, Inkscape, Chromium, Dask workers). CPU seconds are far less distorted than wall time by
other programs sharing the cores, so compare those between runs on a busy machine.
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
    if not path:
        return
    own, children = _cpu()
    before = tuple(_last) or (own, children)
    _last[:] = own, children
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(
            json.dumps(
                {
                    "id": report.nodeid,
                    "when": report.when,
                    "s": round(report.duration, 3),
                    "cpu": round(own - before[0], 3),
                    "cpu_children": round(children - before[1], 3),
                    "outcome": report.outcome,
                    "t": round(time.time(), 1),
                }
            )
            + "\n"
        )


def summary(path: str, by: str = "module") -> list[tuple[str, float, float, float]]:
    """(module or test, wall s, own CPU s, children's CPU s) from a ``$DURLOG`` file, the largest first."""
    totals: dict[str, list[float]] = {}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            r = json.loads(line)
            key = r["id"].split("::")[0] if by == "module" else r["id"]
            t = totals.setdefault(key, [0.0, 0.0, 0.0])
            t[0] += r["s"]
            t[1] += r.get("cpu", 0.0)
            t[2] += r.get("cpu_children", 0.0)
    return sorted(((k, *v) for k, v in totals.items()), key=lambda row: -(row[2] + row[3]))


if __name__ == "__main__":  # python tests/support/durlog.py FILE [test]: the totals per module (or test)
    import sys

    rows = summary(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "module")
    print(f"{'wall s':>8} {'CPU s':>8} {'own':>8} {'children':>8}  {'module' if len(sys.argv) < 3 else 'test'}")
    for key, wall, own, children in rows:
        print(f"{wall:8.1f} {own + children:8.1f} {own:8.1f} {children:8.1f}  {key}")
    wall, own, children = (sum(r[i] for r in rows) for i in (1, 2, 3))
    print(f"{wall:8.1f} {own + children:8.1f} {own:8.1f} {children:8.1f}  total")
