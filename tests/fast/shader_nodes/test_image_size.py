# SPDX-License-Identifier: GPL-3.0-or-later
"""Image sizes as users type them: N (a square) or WxH, in configs, plans and on the command line (one parser)."""

from __future__ import annotations

import pytest

from npr_anatomy_addon.batch import plan as batch_plan
from npr_anatomy_addon.look.illustration import Output
from npr_anatomy_addon.siblings import kinds, schema


@pytest.mark.parametrize(
    "given, want",
    [
        ("320", [320, 320]),
        ("1024x768", [1024, 768]),
        (" 64 X 32 ", [64, 32]),
        (512, [512, 512]),
        ([300, 200], [300, 200]),
    ],
)
def test_n_and_wxh_are_read_everywhere(given, want, tmp_path):
    assert kinds.parse_image_size("--size", given) == want
    assert Output.from_dict({"size": given}).size == want
    plan = tmp_path / "plan.toml"
    (tmp_path / "a.mha").write_bytes(b"")
    plan.write_text(f"scans = ['a.mha']\nsize = {given!r}\n")
    assert batch_plan.load_plan(plan).size == want


@pytest.mark.parametrize("bad", ["abc", "1x2x3", "4", "20000", "64x", True, [64], 0.5])
def test_a_bad_size_says_what_is_expected(bad):
    with pytest.raises(schema.LookError, match=r"--size: expected WxH or N \(a square\)"):
        kinds.parse_image_size("--size", bad)
