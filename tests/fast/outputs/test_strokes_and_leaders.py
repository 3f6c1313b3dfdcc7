# SPDX-License-Identifier: GPL-3.0-or-later
"""The line art's strokes and the labels' layout on drawn images (no render): centre lines on the ridge
at the line's width, chained through junctions; anchors inside the largest part, away from its edges;
labels that overlap neither each other nor the subject, leader lines that never cross; the label
settings read from a look file's table."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from npr_anatomy_addon.look.illustration import Output
from npr_anatomy_addon.outputs import leaders, strokes


def _ring(h, w, cx, cy, r, width):
    """A line image: a circle of radius ``r`` drawn ``width`` px wide, anti-aliased (box profile)."""
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    d = np.abs(np.hypot(xx - cx, yy - cy) - r)
    return np.clip(width / 2 + 0.5 - d, 0.0, 1.0)


@pytest.mark.parametrize("width", [1.5, 3.0, 5.0])
def test_a_drawn_circle_is_one_closed_stroke_on_its_ridge_at_its_width(width):
    img = _ring(128, 128, 63.3, 64.6, 40.0, width)
    found = strokes.centre_lines(img, 0.25)
    assert len(found) == 1 and found[0].closed
    st = found[0]
    radius = np.hypot(st.points[:, 0] - 63.3, st.points[:, 1] - 64.6)
    assert np.abs(radius - 40.0).max() < 0.35, np.abs(radius - 40.0).max()
    assert abs(st.width - width) < 0.35 * max(1.0, width / 3), (st.width, width)
    assert abs(st.length - 2 * np.pi * 40.0) < 0.03 * 2 * np.pi * 40.0
    assert len(st.points) < 80, "simplified: not a point per pixel"


def test_a_junction_keeps_the_straightest_continuation_in_one_stroke():
    """A circle with a spoke: the circle stays one stroke through the T, the spoke is the other."""
    img = _ring(128, 128, 64.0, 64.0, 40.0, 2.0)
    img[30:64, 63:65] = 1.0
    found = sorted(strokes.centre_lines(img, 0.25), key=lambda s: -s.length)
    assert len(found) == 2, [round(s.length) for s in found]
    assert found[0].length > 0.95 * 2 * np.pi * 40 and 25 < found[1].length < 36


def test_two_parallel_lines_are_two_strokes_each_on_its_own_ridge():
    img = np.zeros((64, 96))
    img[20:22, 10:90] = 1.0
    img[27:29, 10:90] = 1.0
    found = strokes.centre_lines(img, 0.25)
    assert len(found) == 2
    ys = sorted(float(np.median(s.points[:, 1])) for s in found)
    assert abs(ys[0] - 21.0) < 0.3 and abs(ys[1] - 28.0) < 0.3, ys
    assert all(abs(s.width - 2.0) < 0.3 for s in found)


def test_the_anchor_is_in_the_largest_part_farthest_from_its_edges():
    mask = np.zeros((100, 100), bool)
    mask[10:90, 10:30] = True  # the largest part: a bar 20 px wide
    mask[60:70, 60:70] = True  # a smaller part
    x, y, area = leaders.anchor(mask)
    assert 10 < x < 30 and 10 < y < 90 and area == 80 * 20
    assert min(x - 10, 30 - x) >= 9, "away from the edges: in the middle of the bar"
    assert leaders.anchor(np.zeros((10, 10), bool)) is None


def _crossings(labels):
    return [(a.name, b.name) for a, b in itertools.combinations(labels, 2) if a.leader.intersects(b.leader)]


def _overlaps(boxes):
    return [
        (i, j)
        for (i, a), (j, b) in itertools.combinations(enumerate(boxes), 2)
        if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]
    ]


@pytest.mark.parametrize("seed", range(6))
def test_labels_overlap_neither_each_other_nor_the_subject_and_leaders_never_cross(seed):
    rng = np.random.default_rng(seed)
    h, w = 300, 300
    yy, xx = np.mgrid[0:h, 0:w]
    subject = ((xx - 150) / 110.0) ** 2 + ((yy - 150) / 140.0) ** 2 < 1.0  # fills most of the frame
    pts = [(x, y) for x, y in rng.uniform(40, 260, (60, 2)) if subject[int(y), int(x)]][:24]
    labels = [
        leaders.Label(f"structure {k}", f"Structure number {k}", p, float(rng.uniform(20, 500)))
        for k, p in enumerate(pts)
    ]
    lay = leaders.place(labels, subject, 11.0)
    assert len(lay.labels) + len(lay.dropped) == len(labels)
    assert len(lay.labels) >= min(len(labels), 2 * int(h // (leaders.LINE_SPACING * 11.0)) - 2)
    assert not _crossings(lay.labels), "leader lines cross"
    boxes = [lab.box(lay.font_px) for lab in lay.labels]
    assert not _overlaps(boxes), "labels overlap"
    sub_cols = np.nonzero(subject.any(axis=0))[0]
    for (x0, y0, x1, y1), lab in zip(boxes, lay.labels):
        assert x1 <= sub_cols[0] or x0 >= sub_cols[-1] + 1, "a label over the subject"
        assert -lay.left <= x0 and x1 <= w + lay.right and 0 <= y0 and y1 <= h, "a label off the canvas"
        assert (lab.side == "LEFT") == (lab.anchor[0] < 150.5), "AUTO: the column on the structure's side"
    assert lay.left > 0 and lay.right > 0, "the canvas widened for the columns"


def test_label_settings_from_a_look_file_choose_text_side_and_which():
    out = Output.from_dict(
        {
            "labels": {
                "enabled": True,
                "side": "RIGHT",
                "items": [{"name": "liver", "text": "Liver (hepar)", "side": "LEFT"}, {"name": "rib_*", "show": False}],
            }
        }
    )
    assert out.labels.enabled and out.labels.items[0].text == "Liver (hepar)"
    subject = np.zeros((100, 100), bool)
    subject[20:80, 30:70] = True
    masks = []
    for name, (r, c) in (("liver", (30, 60)), ("rib_left_5", (50, 40)), ("spleen", (70, 35))):
        m = np.zeros((50, 50), bool)  # at half the image's size
        m[r // 2 - 3 : r // 2 + 3, c // 2 - 3 : c // 2 + 3] = True
        masks.append((name, m))
    cands = leaders.candidates(masks, [("Foramen magnum", (50.0, 25.0))], 0.5, out.labels)
    assert {c.text: c.side for c in cands} == {"Liver (hepar)": "LEFT", "spleen": "RIGHT", "Foramen magnum": "RIGHT"}
    liver = next(c for c in cands if c.name == "liver")
    assert abs(liver.anchor[0] - 60) < 3 and abs(liver.anchor[1] - 30) < 3, "anchors in the image's pixels"
    with pytest.raises(Exception, match="side"):
        Output.from_dict({"labels": {"items": [{"name": "liver", "side": "UP"}]}})


def test_label_settings_survive_a_look_file(tmp_path):
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.illustration import Illustration, Labels, LabelText

    labels = Labels(
        enabled=True,
        side="LEFT",
        font_size=9.5,
        items=[LabelText("liver", "Liver", "RIGHT"), LabelText("rib_*", show=False)],
    )
    ill = Illustration(str(tmp_path / "scan.mha"), output=Output(labels=labels, svg=True, svg_varying_width=True))
    path = config.save(ill, str(tmp_path / "look.toml"))
    text = open(path).read()
    assert "[output.labels]" in text and 'name = "liver"' in text
    back = config.load(path, need_scan=False, allow_outside=True)
    assert back.output.labels == labels and back.output.svg_varying_width
