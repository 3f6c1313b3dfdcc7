# SPDX-License-Identifier: GPL-3.0-or-later
"""A plate from the command line, as a user makes it: two views of the labelled abdomen on an A4 page in
landscape (50 dpi, PREVIEW), as an SVG sized in millimetres with each view inside the margins and apart,
its raster views embedded, its strokes and labels as vectors; the PNG at the paper's size times the dpi; a
PDF of one page of the paper's size; Inkscape reads the SVG."""

from __future__ import annotations

import itertools
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from PIL import Image
from support.paths import ROOT, shared

from npr_anatomy_addon.outputs import plate

SVG = "{http://www.w3.org/2000/svg}"
DPI = 50


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plate")
    out = tmp / "abdomen.svg"
    cmd = [
        sys.executable,
        "-m",
        "npr_anatomy_addon",
        "plate",
        "sample_configs/ct_labels_liver_focus.toml",
        "--scan",
        shared("ct_abdomen", "example_ct.nii.gz"),
        "--labels",
        shared("ct_abdomen", "example_seg.nii.gz"),
        "--views",
        "ANTERIOR,RIGHT",
        "--paper",
        "A4",
        "--orientation",
        "landscape",
        "--dpi",
        str(DPI),
        "--quality",
        "PREVIEW",
        "--name-structures",
        "--output",
        str(out),
        "--cache-dir",
        str(tmp / "cache"),
    ]
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    return out


def _mm(text):
    assert text.endswith("mm"), text
    return float(text[:-2])


def test_the_svg_is_the_paper_in_millimetres_with_the_views_inside_and_apart(made):
    root = ET.parse(made).getroot()
    assert (_mm(root.get("width")), _mm(root.get("height"))) == (297.0, 210.0)
    assert root.get("viewBox") == "0 0 297 210"
    views = [g.find(f"{SVG}svg") for g in root.findall(f"{SVG}g") if g.get("id", "").startswith("view")]
    assert len(views) == 2
    boxes = [tuple(float(v.get(k)) for k in ("x", "y", "width", "height")) for v in views]
    for x, y, w, h in boxes:
        assert x >= plate.MARGIN_MM and y >= plate.MARGIN_MM
        assert x + w <= 297 - plate.MARGIN_MM and y + h <= 210 - plate.MARGIN_MM
    for (ax, ay, aw, ah), (bx, by, bw, bh) in itertools.combinations(boxes, 2):
        assert ax + aw <= bx or bx + bw <= ax or ay + ah <= by or by + bh <= ay
    for v in views:  # the raster embedded, the line art and labels as vectors
        assert v.find(f".//{SVG}image").get("{http://www.w3.org/1999/xlink}href").startswith("data:image/png")
        assert v.findall(f".//{SVG}path")
        assert [t.text for t in v.iter(f"{SVG}text")], "no labels in the view"
    ids = [el.get("id") for el in root.iter() if el.get("id")]
    assert len(ids) == len(set(ids))
    caption = root.find(f"{SVG}text[@id='caption']").text
    assert "ct_labels_liver_focus" in caption and "example_ct" in caption and "Right" in caption


def test_the_png_is_the_paper_at_the_dpi_and_the_pdf_one_page_of_it(made):
    with Image.open(made.with_suffix(".png")) as im:
        assert im.size == (round(297 / 25.4 * DPI), round(210 / 25.4 * DPI))
        assert im.getextrema()[0][0] < 100  # something is drawn on the white paper
    pdf = made.with_suffix(".pdf").read_bytes()
    boxes = re.findall(rb"/MediaBox\s*\[\s*([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s*\]", pdf)
    assert len(re.findall(rb"/Type\s*/Page[^s]", pdf)) == 1 and boxes
    x0, y0, x1, y1 = map(float, boxes[0])
    assert (x1 - x0, y1 - y0) == pytest.approx((297 / 25.4 * 72, 210 / 25.4 * 72), abs=0.5)


@pytest.mark.skipif(shutil.which("inkscape") is None, reason="inkscape not installed")
def test_inkscape_reads_the_plate(made):
    run = subprocess.run(
        ["inkscape", "--query-all", str(made)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "HOME": str(made.parent)},
    )
    ids = {line.split(",")[0] for line in run.stdout.splitlines()}
    assert run.returncode == 0 and {"view1", "view2", "caption"} <= ids, run.stderr[-1000:]
