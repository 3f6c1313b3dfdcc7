# SPDX-License-Identifier: GPL-3.0-or-later
"""A pytest plugin that appends each test phase's duration to the JSON-lines file ``$DURLOG`` as it
finishes, so a run stopped early still says where its time went:

    DURLOG=durations.jsonl .venv/bin/python -m pytest -p support.durlog tests/blender
"""

from __future__ import annotations

import json
import os
import time


def pytest_runtest_logreport(report) -> None:
    path = os.environ.get("DURLOG")
    if not path:
        return
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(
            json.dumps(
                {
                    "id": report.nodeid,
                    "when": report.when,
                    "s": round(report.duration, 3),
                    "outcome": report.outcome,
                    "t": round(time.time(), 1),
                }
            )
            + "\n"
        )
