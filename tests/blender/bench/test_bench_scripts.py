# SPDX-License-Identifier: GPL-3.0-or-later
"""The benchmark scripts run (small, on the CPU), so they cannot rot between the runs that report
their figures: the prepared GPU benchmark, EEVEE's against Cycles, the style benchmark, the image-space
stack's, the import, batch and brain mask benchmarks, the quality benchmark (with its floor) and the work
benchmark (its render everywhere; its counts under valgrind where asked: NPR_ANATOMY_VALGRIND=1). Each
runs its code path once, at a small size, on the fewest cases, without warm-up renders where it has the
option."""

from __future__ import annotations

import importlib.util
import os
import shutil

import pytest
from support.paths import HEAD_SMALL, ROOT


def _bench(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "bench", f"{name}.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def test_gpu_benchmark_runs_on_the_cpu_at_a_small_size(fresh, capsys):
    bench = _bench("bench_gpu")
    assert (
        bench.main(
            [
                "--device",
                "CPU",
                "--size",
                "32x18",
                "--repeat",
                "1",
                "--engines",
                "CYCLES,EEVEE",
                "--qualities",
                "LIVE",
                "--styles",
                "HATCHING",
                "--no-warm",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "Cycles device CPU" in out and "CYCLES  LIVE    NONE" in out and "HATCHING" in out
    eevee = [ln.split() for ln in out.splitlines() if ln.startswith("EEVEE   LIVE")]
    # froxels per frame: 32 x 18 px at DRAFT's 1 px tiles and 192 slices (far inside the live budget)
    assert len(eevee) == 2 and all(float(r[5]) == pytest.approx(32 * 18 * 192 / 1e6, abs=0.01) for r in eevee)


def test_eevee_benchmark_runs_small_and_writes_its_sheet(fresh, capsys, tmp_path):
    bench = _bench("bench_eevee")
    sheet = tmp_path / "sheet.png"
    assert (
        bench.main(
            [
                "--size",
                "24",
                "--cases",
                "toon_bone",
                "--qualities",
                "PREVIEW",
                "--candidates",
                "t4s16a1",
                "--sheet",
                str(sheet),
                "--sheet-cases",
                "toon_bone",
                "--no-warm",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    row = next(ln.split() for ln in out.splitlines() if "t4s16a1" in ln)
    assert row[:6] == ["EEVEE", "t4s16a1", "4", "16", "1", f"{6 * 6 * 16 / 1e6:.3f}"]
    assert "CYCLES  PREVIEW" in out and sheet.exists()


def test_style_and_post_benchmarks_run_small(fresh, capsys, monkeypatch):
    """One shading style and one level part beside plain DVR; one image-space stack (with its auxiliary
    layer) beside the plain render."""
    import sys

    for name, argv in (
        (
            "bench_styles",
            ["--size", "32", "--quality", "DRAFT", "--engines", "CYCLES", "--repeat", "1", "--styles", "TOON"]
            + ["--parts", "+px lines", "--sample", "CT_HEAD_SMALL"],
        ),
        ("bench_post", ["--size", "32", "--repeat", "1", "--stacks", "kuwahara ctx + sobel focus"]),
    ):
        monkeypatch.setattr(sys, "argv", [name, *argv])
        bench = _bench(name)
        bench.main()
    rows = [ln.split() for ln in capsys.readouterr().out.splitlines()]
    assert [r[1] for r in rows if r[:1] == ["CYCLES"]] == ["TOON", "+px"], rows
    stack = next(r for r in rows if r[:3] == ["kuwahara", "ctx", "+"])
    assert float(stack[stack.index("ratio") + 1]) > 0, stack


def test_import_benchmark_runs_small(capsys, monkeypatch):
    """Each import mode beside its floor, its memory and pause, in fresh processes."""
    import sys

    monkeypatch.setattr(sys, "argv", ["bench_import", "--size", "40", "--no-ct-head", "--repeat", "1"])
    _bench("bench_import").main()
    rows = {
        line.split()[0]: line.split()
        for line in capsys.readouterr().out.splitlines()
        if line.split() and line.split()[0] in ("import", "ui")
    }
    assert set(rows) == {"import", "ui"}
    assert all(float(r[1]) > 0 and r[5].endswith("G") and float(r[7]) >= 0 for r in rows.values())


def test_import_benchmark_asks_for_bioxelnodes_where_its_mode_is_named(monkeypatch, tmp_path):
    """The bioxel mode without BioxelNodes' folder, or with a folder that lacks it: one line that says so."""
    import sys

    bench = _bench("bench_import")
    monkeypatch.delenv(bench.bioxel_baseline.ENV, raising=False)
    monkeypatch.setattr(sys, "argv", ["bench_import", "--size", "0", "--no-ct-head", "--modes", "import,bioxel"])
    with pytest.raises(SystemExit, match="mode bioxel: give --bioxelnodes DIR"):
        bench.main()
    monkeypatch.setattr(sys, "argv", ["bench_import", "--size", "0", "--no-ct-head", "--bioxelnodes", str(tmp_path)])
    with pytest.raises(SystemExit, match="no BioxelNodes package there"):
        bench.main()


@pytest.mark.skipif(
    not os.environ.get("NPR_BENCH_BIOXELNODES"),
    reason="BioxelNodes 2.0.3 not set up (bench/setup_bioxelnodes.sh DIR; NPR_BENCH_BIOXELNODES=DIR)",
)
def test_import_benchmark_times_bioxelnodes_beside_ours(capsys, monkeypatch):
    """BioxelNodes' own import of the same scan, interleaved with ours, and the ratio of the two."""
    import sys

    monkeypatch.setattr(
        sys, "argv", ["bench_import", "--size", "40", "--no-ct-head", "--repeat", "1", "--modes", "import"]
    )
    _bench("bench_import").main()
    lines = capsys.readouterr().out.splitlines()
    bioxel = next(ln.split() for ln in lines if ln.split()[:1] == ["bioxel"])
    assert float(bioxel[1]) > 0 and bioxel[5].endswith("G") and float(bioxel[9]) > 0  # wall, peak, .vdb written
    versus = next(ln for ln in lines if "ours / BioxelNodes: import" in ln)
    # its dialog's default Bioxel Size of 1 mm halves the synthetic scan's 0.5 mm voxels
    assert "its layer 20x20x20 (Bioxel Size 1," in versus
    assert lines[-1].startswith("BioxelNodes 2.0.3: measured")


def test_batch_benchmark_runs_small(capsys):
    from support.paths import HEAD_SMALL

    bench = _bench("bench_batch")
    assert (
        bench.main(["--size", "32", "--views", "ANTERIOR", "--workers", "1", "--rounds", "1", "--scans", HEAD_SMALL])
        == 0
    )
    out = capsys.readouterr().out
    assert "2 jobs (1 scans x 2 looks x 1 views)" in out and "x" in out.splitlines()[-1]


def test_quality_benchmark_runs_small_with_its_floor(fresh, capsys):
    bench = _bench("bench_quality")
    assert (
        bench.main(
            [
                "--size",
                "32",
                "--cases",
                "ct_head",
                "--ref-samples",
                "2",
                "--candidates",
                "1x1.5f",
                "--floor",
                "--repeat",
                "1",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "1x1.5f" in out and "plain DVR material" in out
    floors = [line.split() for line in out.splitlines() if line.strip().startswith(("PREVIEW ", "DRAFT ", "FINAL "))]
    assert [f[0] for f in floors] == ["PREVIEW", "DRAFT", "FINAL"] and all(f[-1].endswith("x)") for f in floors)


def test_work_benchmark_renders_each_kind_of_case(fresh):
    """What the work benchmark runs under valgrind: one frame of a case, without valgrind here."""
    bench = _bench("bench_work")
    for case in ("DVR", "+px lines"):
        assert bench.main(["--render", case, "--size", "16", "--sample", "CT_HEAD_SMALL"]) == 0


# valgrind makes this the suite's longest test (minutes): it counts, a benchmark's job, so it runs where asked
# (NPR_ANATOMY_VALGRIND=1, e.g. before reporting bench_work's figures); the render path above runs always
@pytest.mark.skipif(
    shutil.which("valgrind") is None or os.environ.get("NPR_ANATOMY_VALGRIND") != "1",
    reason="needs valgrind and NPR_ANATOMY_VALGRIND=1",
)
def test_work_benchmark_counts_the_grid_reads(capsys):
    bench = _bench("bench_work")
    assert bench.main(["--size", "16", "--cases", "DVR,+px lines", "--jobs", "2", "--sample", "CT_HEAD_SMALL"]) == 0
    rows = {line[:12].strip(): line[12:].split() for line in capsys.readouterr().out.splitlines()[2:]}
    # evals, float, vec3, img, Ir per eval, Ir ratio: plain DVR reads the density only; the pixel-width
    # contours read the normal and both curvature grids on the bone's samples
    assert rows["DVR"][1:4] == ["1.00", "0.00", "0.00"] and rows["DVR"][5] == "1.00x"
    assert float(rows["+px lines"][2]) > 0 and int(rows["+px lines"][0]) > 0


def test_brain_mask_benchmark_times_a_scan(fresh, capsys):
    """The brain mask's benchmark on the bundled small CT head (no brain there: its time still counts)."""
    bench = _bench("bench_brain_mask")
    assert bench.main(["--no-overlap", "--scan", HEAD_SMALL, "--repeat", "1"]) == 0
    assert "of the import's time" in capsys.readouterr().out
