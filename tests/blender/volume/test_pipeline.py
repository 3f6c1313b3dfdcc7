# SPDX-License-Identifier: GPL-3.0-or-later
"""Grids in .vdb files: content, sparsity, cache behaviour, progress and cancelling."""

from __future__ import annotations

import os
import shutil
import time

import numpy as np
import pytest
from support.paths import HEAD, HEAD_SMALL, copy_sample

from npr_anatomy_addon.core.errors import Cancelled
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.ui.import_job import ImportJob
from npr_anatomy_addon.volume.normalise import Progress
from npr_anatomy_addon.volume.pipeline import cache_paths, prepare_volume
from npr_anatomy_addon.volume.vdb_grids import openvdb_module, read_active, read_vdb_metadata


def test_vdb_holds_two_grids_in_object_space(cache_dir):
    pv = prepare_volume(HEAD_SMALL, ImportSettings(orientation="LPI"), cache_dir)
    vdb = openvdb_module()
    grids, meta = vdb.readAll(pv.vdb_path)
    by_name = {g.name: g for g in grids}
    assert set(by_name) == {"density", "normal"}  # the gradient magnitude: the normal's length
    assert by_name["density"].valueTypeName == "float"
    assert by_name["normal"].valueTypeName == "vec3s"
    lo, hi = by_name["density"].evalMinMax()
    assert lo >= 0.0 and 0.99 <= hi <= 1.0
    # the world position of the grid's centre voxel is the scan's centre (centred at the origin)
    centre = by_name["density"].transform.indexToWorld((46, 31.5, 31.5))
    assert np.allclose(centre, (0, 0, 0), atol=1e-3)
    assert read_vdb_metadata(pv.vdb_path)["size"] == [64, 64, 93]
    del grids, by_name


def test_ct_head_vdb_is_sparse(cache_dir):
    """Air is inactive: the .vdb is at most 30% of the dense float32 size of its three grids."""
    pv = prepare_volume(HEAD, ImportSettings(orientation="LPI"), cache_dir)
    voxels = 256 * 256 * 113
    dense = voxels * 4 * (1 + 3 + 1)
    ratio = os.path.getsize(pv.vdb_path) / dense
    assert ratio <= 0.30, f".vdb is {ratio:.1%} of the dense size"
    vdb = openvdb_module()
    g = vdb.read(pv.vdb_path, "density")
    assert g.activeVoxelCount() < 0.5 * voxels
    assert 0.2 < pv.meta["active_fraction"] < 0.5
    del g


def test_cache_reuses_and_invalidates(cache_dir, tmp_path):
    src = copy_sample(tmp_path)
    path = src / "headsq.mhd"
    settings = ImportSettings(orientation="LPI")
    first = prepare_volume(path, settings, cache_dir)
    assert not first.from_cache
    mtime = os.stat(first.vdb_path).st_mtime_ns
    t = time.perf_counter()
    again = prepare_volume(path, settings, cache_dir)
    assert again.from_cache and again.vdb_path == first.vdb_path
    assert os.stat(first.vdb_path).st_mtime_ns == mtime
    assert time.perf_counter() - t < 0.5
    other = prepare_volume(path, ImportSettings(orientation="LPI", smoothing=2.0), cache_dir)
    assert not other.from_cache and other.vdb_path != first.vdb_path
    # editing the source invalidates the entry
    os.utime(src / "headsq.raw", ns=(mtime + 10**9, mtime + 10**9))
    assert cache_paths(path, settings, cache_dir)[0] != first.vdb_path
    assert not prepare_volume(path, settings, cache_dir).from_cache
    # the import never writes into the data folder
    assert sorted(p.name for p in src.iterdir()) == ["COPYRIGHT.txt", "headsq.mhd", "headsq.raw"]


def test_metadata_records_original_units(cache_dir):
    pv = prepare_volume(HEAD, ImportSettings(orientation="LPI"), cache_dir)
    m = pv.meta
    assert m["value_min"] == 0 and m["value_max"] == 3272
    assert m["mapping"]["mode"] == "PERCENTILE" and m["mapping"]["low"] == 0.0
    assert m["spacing"] == [1.0, 1.0, 2.0] and m["size"] == [256, 256, 113]
    assert m["voxel_size"] == pytest.approx(0.001)
    assert len(m["histogram"]) == 64 and max(m["histogram"]) == 1.0
    assert m["settings"]["orientation"] == "LPI"


def test_progress_is_reported(cache_dir):
    seen = []
    prepare_volume(HEAD_SMALL, ImportSettings(), cache_dir, Progress(lambda f, msg: seen.append((f, msg))))
    fractions = [f for f, _ in seen]
    assert fractions[-1] == pytest.approx(1.0)
    assert all(b >= a - 1e-9 for a, b in zip(fractions, fractions[1:])), "progress never goes back"
    messages = {m for _, m in seen}
    assert {"Reading scan", "Computing gradients", "Writing OpenVDB grids"} <= messages


def test_cancel_leaves_no_cache_files(cache_dir):
    job = ImportJob([HEAD], ImportSettings(), cache_dir)
    job.progress._callback = lambda f, m: job.cancel() if f > 0.3 else None
    job.start()
    job.thread.join(60)
    job.finish()
    assert isinstance(job.error, Cancelled)
    assert os.listdir(cache_dir) == []


def test_worker_thread_keeps_main_thread_free(cache_dir):
    """The import runs on a thread; the main thread (Blender's UI) keeps getting time slices."""
    job = ImportJob([HEAD], ImportSettings(), cache_dir).start()
    gaps, last = [], time.perf_counter()
    while not job.done:
        time.sleep(0.01)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    job.finish()
    assert job.error is None and job.results[0].vdb_path
    assert len(gaps) > 20
    assert np.percentile(gaps, 95) < 0.1, f"main thread starved: 95th percentile gap {np.percentile(gaps, 95):.3f} s"


@pytest.fixture
def segments(monkeypatch):
    """The names of the shared memory segments the import makes; ``left()`` those still there (on
    Linux, where they show in /dev/shm; other processes' segments do not count)."""
    from multiprocessing import shared_memory

    from npr_anatomy_addon.volume import grid_writer

    made = []

    class Recorded(shared_memory.SharedMemory):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self.name.lstrip("/"))

    monkeypatch.setattr(grid_writer.shared_memory, "SharedMemory", Recorded)

    class Segments:
        names = made

        @staticmethod
        def left() -> list:
            return [n for n in made if os.path.exists(os.path.join("/dev/shm", n))]

    return Segments


def test_the_writer_process_writes_what_writing_here_would(cache_dir, tmp_path, monkeypatch, segments):
    """For a UI (``responsive``), the grids are built and written by a separate Python that reads the
    arrays from shared memory (the write then holds no GIL here): the file is the same as writing in this
    process, which the command line does, and what happens when no Python can be started. No shared
    memory is left behind."""
    from npr_anatomy_addon.volume import grid_writer

    seen = []
    child = prepare_volume(
        HEAD_SMALL,
        ImportSettings(),
        cache_dir,
        Progress(lambda f, m: seen.append((f, m))),
        use_cache=False,
        responsive=True,
    )
    assert len(segments.names) == 2 and segments.left() == []  # density and normal, both freed
    writing = [f for f, m in seen if m == "Writing OpenVDB grids"]
    assert len(writing) > 4 and writing == sorted(writing)  # the writer's progress arrives, in order
    here = prepare_volume(HEAD_SMALL, ImportSettings(), str(tmp_path / "here"), use_cache=False)
    monkeypatch.setattr(grid_writer, "writer_python", lambda: None)
    fallback = prepare_volume(
        HEAD_SMALL, ImportSettings(), str(tmp_path / "fallback"), use_cache=False, responsive=True
    )
    a, meta_a = read_active(child.vdb_path)
    for other in (here, fallback):
        b, meta_b = read_active(other.vdb_path)
        assert meta_a == meta_b and set(a) == set(b) == {"density", "normal"}
        for name in a:
            assert np.array_equal(a[name][0], b[name][0]) and a[name][1:3] == b[name][1:3]
            assert np.allclose(a[name][3], b[name][3])


def test_the_writer_finishes_the_normals_of_a_scan_of_several_slabs(cache_dir, monkeypatch, segments):
    """A scan bigger than one gradient slab keeps -grad as half floats until the gradient scale is known; the
    .vdb writer (here, and the writer process for a UI) finishes them while it builds the normal grid, so the
    grid holds the finished normals rounded to half floats once, and only the tissue's box is copied. For a UI
    the density and the normals are computed into the shared memory the writer reads (no copies of them)."""
    from npr_anatomy_addon.io.readers import read_scan
    from npr_anatomy_addon.volume import gradients, normalise
    from npr_anatomy_addon.volume.vdb_grids import read_array

    monkeypatch.setattr(gradients, "SLAB_VOXELS", 64 * 64 * 30)  # HEAD_SMALL's 93 slices: four slabs
    grids = normalise.compute_grids(read_scan(HEAD_SMALL), ImportSettings())
    assert grids.normal.dtype == np.float16 and grids.normal_factor is not None
    want = grids.finished_normal().astype(np.float16).astype(np.float32)
    assert 0.99 < np.sqrt((want**2).sum(-1)).max() <= 1.0 + 2.0**-10  # at most 1, but for the rounding
    vdb = openvdb_module()
    for responsive in (False, True):
        pv = prepare_volume(HEAD_SMALL, ImportSettings(), cache_dir, use_cache=False, responsive=responsive)
        g = vdb.read(pv.vdb_path, "normal")
        flip = bool(g["npr_flip"]) if "npr_flip" in g else False
        assert np.array_equal(read_array(g, want.shape, flip), want), responsive
        assert g.activeVoxelCount() == np.count_nonzero(want.any(axis=-1))
        del g
    assert len(segments.names) == 2 and segments.left() == []  # the density's and the normals', freed


def test_grids_filled_in_rows_of_leaves_hold_the_array(monkeypatch):
    """An array copied into a grid several rows of leaf nodes per call (fewer at the start when its first slice
    is not a leaf's first), mirrored or not, reads back as it was, its zeros inactive."""
    from npr_anatomy_addon.volume import vdb_grids as vdb_mod

    monkeypatch.setattr(vdb_mod, "FILL_VOXELS", 16 * 20 * 24)  # two rows of leaves (16 slices) per call
    values = np.random.default_rng(6).random((45, 20, 24, 3), dtype=np.float32)
    values[values[..., 0] < 0.3] = 0.0
    xform = openvdb_module().createLinearTransform([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    for flip in (False, True):
        for z0 in (0, 3):
            grid = vdb_mod.new_grid("normal", True, False, xform, flip)
            vdb_mod.fill_grid(grid, values, flip, (z0, 0, 0))
            back = vdb_mod.read_array(grid, (45 + z0, 20, 24, 3), flip)[z0:]
            assert np.array_equal(back, values), (flip, z0)
            assert grid.activeVoxelCount() == np.count_nonzero(values.any(axis=-1))
            del grid
    del xform


def test_a_failing_writer_leaves_nothing_and_says_why(cache_dir, monkeypatch, segments):
    import subprocess
    import sys

    from npr_anatomy_addon.volume import grid_writer

    def broken():
        return subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import sys; sys.stdin.buffer.read(8); "
                "sys.stderr.write('MemoryError: no room for the grids\\n'); sys.exit(3)",
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )

    monkeypatch.setattr(grid_writer, "start_process", broken)
    with pytest.raises(OSError, match="writing the grids failed: MemoryError: no room for the grids"):
        prepare_volume(HEAD_SMALL, ImportSettings(), cache_dir, use_cache=False, responsive=True)
    assert [f for f in os.listdir(cache_dir) if f.endswith(".vdb") or f.startswith(".tmp")] == []
    assert segments.names and segments.left() == []


def _children() -> list:
    return [
        pid for task in os.listdir("/proc/self/task") for pid in open(f"/proc/self/task/{task}/children").read().split()
    ]


def test_a_writer_started_early_is_stopped_when_the_import_fails_before_the_write(cache_dir, tmp_path):
    """For a UI the writer's Python starts with the import (it loads while the grids are computed): a
    scan that turns out bad stops it too, and the error is the scan's."""
    from npr_anatomy_addon.core.errors import ScanError

    bad = tmp_path / "bad.mha"
    bad.write_bytes(open(HEAD_SMALL, "rb").read()[:4000])  # header and a truncated body
    before = _children()
    with pytest.raises(ScanError, match="bad.mha"):
        prepare_volume(str(bad), ImportSettings(), cache_dir, use_cache=False, responsive=True)
    assert _children() == before


@pytest.mark.parametrize("responsive", [False, True])
def test_cancelling_while_the_grids_are_written_stops_the_writer(cache_dir, responsive, segments):
    progress = Progress()
    seen = []

    def on(f, msg):
        if msg == "Writing OpenVDB grids" and f > 0.8:
            seen.append(f)
            progress.cancel()

    progress._callback = on
    with pytest.raises(Cancelled):
        prepare_volume(HEAD, ImportSettings(), cache_dir, progress, use_cache=False, responsive=responsive)
    assert seen and os.listdir(cache_dir) == [] and segments.left() == []
    assert bool(segments.names) == responsive


def test_unreadable_cache_entry_is_recomputed(cache_dir):
    pv = prepare_volume(HEAD_SMALL, ImportSettings(), cache_dir)
    with open(pv.vdb_path[:-4] + ".json", "w") as fh:
        fh.write("{broken")
    again = prepare_volume(HEAD_SMALL, ImportSettings(), cache_dir)
    assert not again.from_cache and os.path.getsize(again.vdb_path) > 0


def test_cache_default_is_per_user_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    pv = prepare_volume(HEAD_SMALL, ImportSettings())
    assert pv.vdb_path.startswith(str(tmp_path / "xdg" / "npr_anatomy"))
    shutil.rmtree(tmp_path / "xdg")


def test_modality_and_tissue_classes_are_stored(cache_dir):
    """MRI: the scan's own histogram classes (Otsu), ascending inside its value range, the modality
    as the import says; CT in HU: the physical classes; a DICOM series: the Modality tag."""
    from support.paths import shared

    mri = prepare_volume(shared("mri_head", "MR.nii.gz"), ImportSettings(modality="MRI_T1"), cache_dir).meta
    assert mri["modality"] == "MRI_T1" and mri["classes"]["method"] == "otsu"
    bounds = mri["classes"]["bounds"]
    assert len(bounds) == 3 and bounds == sorted(bounds)
    assert mri["value_min"] < bounds[0] < bounds[-1] < mri["value_max"]
    assert all(0.0 < d < 1.0 for d in mri["classes"]["density"])
    three = prepare_volume(shared("mri_head", "MR.nii.gz"), ImportSettings(class_count=3), cache_dir).meta
    assert three["modality"] == "OTHER" and len(three["classes"]["bounds"]) == 2
    ct = prepare_volume(shared("ct_abdomen", "example_ct.nii.gz"), ImportSettings(), cache_dir).meta
    assert ct["modality"] == "CT" and ct["classes"]["names"][-2:] == ["bone", "metal"]
    dicom = prepare_volume(shared("ct_abdomen", "dicom_slab"), ImportSettings(), cache_dir).meta
    assert dicom["modality"] == "CT" and dicom["classes"]["method"] == "hu"
