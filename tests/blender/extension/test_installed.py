# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on installed into the Python that has bpy (``pip install -e .``, as ``make`` does): the
``npr-anatomy`` command and ``python -m npr_anatomy_addon`` work from a folder outside the repository, and
a batch runs on a real Dask cluster started as the README says (``dask scheduler``, two ``dask worker
... --nthreads 1``, all in a folder outside the repository, without PYTHONPATH)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from importlib import metadata

import numpy as np
import pytest
from PIL import Image
from support.paths import HEAD_SMALL, ROOT

BIN = os.path.dirname(sys.executable)


def _installed() -> None:
    """Skip unless this checkout is what the Python imports from anywhere (the editable install)."""
    try:
        metadata.distribution("npr-anatomy")
    except metadata.PackageNotFoundError:
        pytest.skip("the add-on is not installed in this Python: pip install -e . (make does it)")


def _env() -> dict:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    return env


def _run(args: list, cwd, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)


def test_the_command_and_the_module_run_from_any_folder(tmp_path):
    _installed()
    where = _run(
        [
            sys.executable,
            "-c",
            "import npr_anatomy_addon, shader_nodes; print(npr_anatomy_addon.__file__, shader_nodes.__file__)",
        ],
        tmp_path,
    )
    assert where.returncode == 0, where.stderr
    assert all(p.startswith(ROOT + os.sep) for p in where.stdout.split()), "imports this checkout"
    out = tmp_path / "demo.png"
    cli = _run(
        [
            os.path.join(BIN, "npr-anatomy"),
            "demo",
            "--sample",
            "CT_HEAD_SMALL",
            "--size",
            "48x40",
            "--quality",
            "DRAFT",
            "--output",
            "demo.png",
            "--cache-dir",
            "cache",
        ],
        tmp_path,
    )
    assert cli.returncode == 0, cli.stderr
    assert Image.open(out).size == (96, 40)  # the front and left views side by side
    assert (np.asarray(Image.open(out).convert("L")) < 200).sum() > 100, "the head, not an empty frame"
    mod = _run(
        [
            sys.executable,
            "-m",
            "npr_anatomy_addon",
            "render",
            os.path.join(ROOT, "sample_configs", "toon_bone.toml"),
            "--scan",
            HEAD_SMALL,
            "--size",
            "40",
            "--quality",
            "DRAFT",
            "--output",
            "r.png",
            "--cache-dir",
            "cache",
        ],
        tmp_path,
    )
    assert mod.returncode == 0, mod.stderr
    assert Image.open(tmp_path / "r.png").size == (40, 40)


def _wait_for(path, proc, seconds: float) -> dict:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise AssertionError(f"the scheduler stopped: {proc.stderr.read()[-2000:]}")
        try:
            with open(path) as fh:
                return json.load(fh)
        except (OSError, ValueError):
            time.sleep(0.2)
    raise AssertionError(f"no scheduler file after {seconds} s")


def _stop(procs: list) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)


def test_a_batch_on_a_real_dask_scheduler_and_two_workers(tmp_path):
    _installed()
    pytest.importorskip("distributed")
    from distributed import Client

    (tmp_path / "scans").mkdir()
    for name in ("headsq.mhd", "headsq.raw"):
        os.symlink(os.path.join(os.path.dirname(HEAD_SMALL), name), tmp_path / "scans" / name)
    plan = tmp_path / "plan.toml"
    plan.write_text(
        'output = "figures"\nscans = ["scans/headsq.mhd"]\nviews = ["ANTERIOR", "LEFT"]\n'
        'size = "64"\nquality = "DRAFT"\n'
    )
    cluster = tmp_path / "cluster"
    cluster.mkdir()
    log = lambda name: open(cluster / name, "w")  # noqa: E731 - the processes' output, read on failure
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "dask",
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    "scheduler.json",
                ],
                cwd=cluster,
                env=_env(),
                stdout=log("scheduler.log"),
                stderr=subprocess.PIPE,
                text=True,
            )
        )
        address = _wait_for(cluster / "scheduler.json", procs[0], 60)["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for k in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        "dask",
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                        "--name",
                        f"w{k}",
                    ],
                    cwd=cluster,
                    env=_env(),
                    stdout=log(f"w{k}.out"),
                    stderr=log(f"w{k}.log"),
                )
            )
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=120)
            workers = set(client.run(os.getpid).values())
        batch = _run(
            [
                sys.executable,
                "-m",
                "npr_anatomy_addon",
                "batch",
                str(plan),
                "--scheduler",
                address,
                "--no-progress",
                "--cache-dir",
                "cache",
            ],
            tmp_path,
            timeout=400,
        )
        assert batch.returncode == 0, batch.stdout + batch.stderr
    finally:
        _stop(procs)
    summary = json.loads((tmp_path / "figures" / "summary.json").read_text())
    assert summary["workers"] == "dask" and [r["status"] for r in summary["results"]] == ["done", "done"], summary
    assert {r["pid"] for r in summary["results"]} <= workers, "rendered on the cluster's workers"
    for r in summary["results"]:
        px = np.asarray(Image.open(r["output"]).convert("RGBA"))
        assert px.shape == (64, 64, 4) and (px[..., 3] > 0).sum() > 200, r["name"]
