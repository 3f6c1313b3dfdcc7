# SPDX-License-Identifier: GPL-3.0-or-later
"""The prepared GPU benchmark runs (here on the CPU, small), so it cannot rot before a GPU is lent."""

from __future__ import annotations

import importlib.util
import os

from conftest import ROOT


def test_gpu_benchmark_runs_on_the_cpu_at_a_small_size(fresh, capsys):
    spec = importlib.util.spec_from_file_location("bench_gpu", os.path.join(ROOT, "bench", "bench_gpu.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--device", "CPU", "--size", "48x27", "--repeat", "1", "--engines", "CYCLES",
                       "--qualities", "DRAFT", "--styles", "HATCHING"]) == 0
    out = capsys.readouterr().out
    assert "Cycles device CPU" in out and "CYCLES  DRAFT   NONE" in out and "HATCHING" in out
