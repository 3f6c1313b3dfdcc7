# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch plans on warm local workers and on a Dask LocalCluster: the same images, resumable, a bad
scan fails only its jobs, a killed worker leaves no partial file and its job is redone."""

from __future__ import annotations

import csv
import json
import os

import numpy as np
import pytest
from PIL import Image
from support.paths import HEAD_SMALL, ROOT, copy_sample

from npr_anatomy_addon.batch import plan as batch_plan
from npr_anatomy_addon.batch import runner as batch
from npr_anatomy_addon.batch.plan import JOB_KEY
from npr_anatomy_addon.core.png_metadata import read_text

LOOKS = [os.path.join(ROOT, "sample_configs", n) for n in ("hatched_skull.toml", "phong_bone_xtoon_skin.toml")]


def _plan(tmp_path, scans, looks=LOOKS, views=("ANTERIOR", "LEFT"), name="plan.toml", **extra):
    text = (
        f"output = 'out'\nscans = {json.dumps([str(s) for s in scans])}\nlooks = {json.dumps(looks)}\n"
        f"views = {json.dumps(list(views))}\nsize = [64, 64]\nquality = 'DRAFT'\n"
        + "".join(f"{k} = {json.dumps(v)}\n" for k, v in extra.items())
    )
    path = tmp_path / name
    path.write_text(text)
    return batch_plan.load_plan(path)


def _pixels(path):
    return np.asarray(Image.open(path).convert("RGBA"))


@pytest.fixture
def two_scans(tmp_path):
    src = copy_sample(tmp_path)
    other = tmp_path / "other"
    other.mkdir()
    import SimpleITK as sitk

    img = sitk.ReadImage(HEAD_SMALL)
    sitk.WriteImage(img[8:56, 8:56, 10:80], str(other / "cropped.nii.gz"))  # a second, different scan
    return [src / "headsq.mhd", other / "cropped.nii.gz"]


def test_local_pool_and_dask_cluster_give_the_same_images_and_reruns_do_nothing(tmp_path, two_scans):
    from distributed import Client, LocalCluster

    cache = str(tmp_path / "cache")
    plan = _plan(tmp_path, two_scans)
    assert len(plan.jobs) == 8
    local = batch.run(plan, workers=2, cache_dir=cache, progress=False)
    assert local["failed"] == 0 and all(r["status"] == "done" for r in local["results"]), local
    assert len({r["pid"] for r in local["results"]}) == 2, "two warm workers shared the jobs"
    images = {r["name"]: _pixels(r["output"]) for r in local["results"]}
    for r in local["results"]:
        assert read_text(r["output"])[JOB_KEY] == r["key"]
        assert images[r["name"]][..., 3].max() > 200, r["name"]
    assert not np.array_equal(images["headsq-hatched_skull-anterior"], images["headsq-hatched_skull-left"])
    # a rerun skips every finished image
    again = batch.run(plan, workers=2, cache_dir=cache, progress=False)
    assert again["skipped"] == 8 and {r["status"] for r in again["results"]} == {"skipped"}
    # the same plan on a Dask cluster of two worker processes, into another folder
    dask_plan = batch_plan.load_plan(plan.path, str(tmp_path / "dask_out"))
    with batch.spawnable_path():  # this test process has imported bpy: workers must not see its script paths
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    with cluster, Client(cluster) as client:
        remote = batch.run(dask_plan, scheduler=client, cache_dir=cache, progress=False)
    assert remote["failed"] == 0 and len(remote["results"]) == 8
    for r in remote["results"]:
        assert np.array_equal(_pixels(r["output"]), images[r["name"]]), r["name"]
    # the summary and the contact sheet
    rows = list(csv.DictReader(open(tmp_path / "out" / "summary.csv")))
    assert len(rows) == 8 and {r["status"] for r in rows} == {"skipped"}
    assert Image.open(tmp_path / "out" / "contact_sheet.png").size[0] == 6 * 64


def test_a_bad_scan_fails_only_its_jobs(tmp_path, two_scans, capsys):
    from npr_anatomy_addon.__main__ import main

    bad = tmp_path / "broken.nii.gz"
    bad.write_bytes(open(two_scans[1], "rb").read()[:400])  # cut: a damaged file
    plan = _plan(tmp_path, [two_scans[0], bad, tmp_path / "gone.mha"], looks=LOOKS[:1], views=["ANTERIOR"])
    rc = main(["batch", plan.path, "--workers", "1", "--cache-dir", str(tmp_path / "cache"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 1 and "FAILED broken-hatched_skull-anterior" in err and "damaged" in err, err
    assert "FAILED gone-hatched_skull-anterior" in err and "file not found" in err, err
    summary = json.load(open(tmp_path / "out" / "summary.json"))
    status = {r["name"]: (r["status"], r["attempts"]) for r in summary["results"]}
    assert status == {
        "headsq-hatched_skull-anterior": ("done", 1),
        "broken-hatched_skull-anterior": ("failed", 2),
        "gone-hatched_skull-anterior": ("failed", 2),
    }
    assert not (tmp_path / "out" / "broken-hatched_skull-anterior.png").exists()


def test_a_killed_worker_leaves_no_partial_file_and_its_job_is_redone(tmp_path, two_scans):
    from support import batch_kill

    plan = _plan(tmp_path, two_scans[:1], looks=LOOKS[:1])
    summary = batch.run(plan, workers=2, cache_dir=str(tmp_path / "cache"), progress=False, runner=batch_kill.run)
    out = tmp_path / "out"
    assert (out / batch_kill.MARKER).read_text() == "headsq-hatched_skull-left", "the worker was killed"
    status = {r["name"]: r["status"] for r in summary["results"]}
    assert status == {"headsq-hatched_skull-anterior": "done", "headsq-hatched_skull-left": "done"}
    assert not [n for n in os.listdir(out) if n.startswith(".npr-anatomy")], "no half-written image is left"
    assert _pixels(out / "headsq-hatched_skull-left.png")[..., 3].max() > 200


def test_the_shipped_example_plan_renders_from_a_fresh_clone(tmp_path):
    """sample_configs/batch_example.toml names the bundled scans and shipped looks relative to itself: it
    renders as shipped (here at 64 px into a temporary folder), the cutaway look cutting the skin open."""
    plan = batch_plan.load_plan(os.path.join(ROOT, "sample_configs", "batch_example.toml"), str(tmp_path / "out"))
    assert len(plan.jobs) == 6 and plan.size == [256, 256] and all(os.path.isfile(j.scan) for j in plan.jobs)
    plan.size = [64, 64]
    summary = batch.run(plan, workers=2, cache_dir=str(tmp_path / "cache"), progress=False)
    assert summary["failed"] == 0 and len(summary["results"]) == 6, summary
    assert (tmp_path / "out" / "summary.csv").is_file() and (tmp_path / "out" / "contact_sheet.png").is_file()
    px = {r["name"]: _pixels(r["output"]).astype(int) for r in summary["results"]}
    cut, whole = px["headsq-cutaway_skull-anterior"], px["headsq-focus_context_skull-anterior"]
    assert (cut[..., 3] > 0).sum() > 400, "the head, not an empty frame"
    # the patient's left is the image's right: cut there, the same as the whole head on the other side
    assert np.abs(cut[:, 40:] - whole[:, 40:]).mean() > 3 * np.abs(cut[:, :24] - whole[:, :24]).mean()
