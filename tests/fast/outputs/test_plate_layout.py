# SPDX-License-Identifier: GPL-3.0-or-later
"""A plate's page: the papers' sizes in both orientations, the views' boxes inside the margins and above the
caption, apart from each other and as large as the grid allows; their pixels at a print resolution; a bad
paper or view count said in words."""

from __future__ import annotations

import itertools

import pytest

from npr_anatomy_addon.core.errors import NprAnatomyError
from npr_anatomy_addon.outputs import plate


def test_papers_in_millimetres_both_ways():
    assert plate.paper_mm("A4") == (210.0, 297.0)
    assert plate.paper_mm("a3", "landscape") == (420.0, 297.0)
    assert plate.paper_mm("LETTER") == pytest.approx((215.9, 279.4))
    with pytest.raises(NprAnatomyError, match="A4, A3, LETTER"):
        plate.paper_mm("B5")
    with pytest.raises(NprAnatomyError, match="portrait or landscape"):
        plate.paper_mm("A4", "sideways")


@pytest.mark.parametrize("paper,orientation", itertools.product(plate.PAPERS, plate.ORIENTATIONS))
def test_views_lie_inside_the_margins_and_apart(paper, orientation):
    w, h = plate.paper_mm(paper, orientation)
    for n in range(1, plate.MAX_VIEWS + 1):
        boxes = plate.layout(n, (w, h))
        assert len(boxes) == n
        for x, y, bw, bh in boxes:
            assert x >= plate.MARGIN_MM - 1e-9 and y >= plate.MARGIN_MM - 1e-9
            assert x + bw <= w - plate.MARGIN_MM + 1e-9
            assert y + bh + plate.VIEW_CAPTION_MM <= h - plate.MARGIN_MM - plate.CAPTION_MM + 1e-9
            assert min(bw, bh) > 40  # a view is a picture, not a stamp
        for (ax, ay, aw, ah), (bx, by, bw, bh) in itertools.combinations(boxes, 2):
            assert ax + aw <= bx or bx + bw <= ax or ay + ah <= by or by + bh <= ay


def test_two_views_go_side_by_side_on_landscape_and_stacked_on_portrait():
    (ax, ay, _, _), (bx, by, _, _) = plate.layout(2, plate.paper_mm("A4", "landscape"))
    assert ay == by and bx > ax
    (ax, ay, _, _), (bx, by, _, _) = plate.layout(2, plate.paper_mm("A4"))
    assert ax == bx and by > ay


def test_pixels_at_the_print_resolution_and_bad_counts():
    assert plate.pixels((0, 0, 25.4, 50.8), 300) == (300, 600)
    with pytest.raises(NprAnatomyError, match="1 to 4"):
        plate.layout(5, (210, 297))
