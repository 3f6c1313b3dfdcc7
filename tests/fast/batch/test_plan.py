# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch plans without Blender: a CSV plan expands to named jobs; a bad plan file says which key is
wrong; a job's content key changes with what its image depends on."""

from __future__ import annotations

import os
import shutil

import pytest
from support.paths import HEAD_SMALL, ROOT

from npr_anatomy_addon.batch import plan as batch_plan
from npr_anatomy_addon.core.errors import LookError

LOOKS = [os.path.join(ROOT, "sample_configs", n) for n in ("hatched_skull.toml", "phong_bone_xtoon_skin.toml")]


def test_csv_plan_and_plan_errors(tmp_path):
    shutil.copy(HEAD_SMALL, tmp_path / "a.mhd")
    (tmp_path / "plan.csv").write_text("scan,look,view\na.mhd,,LEFT\na.mhd,%s,\n" % LOOKS[0])
    plan = batch_plan.load_plan(tmp_path / "plan.csv")
    assert [j.name for j in plan.jobs] == ["a-default-left", "a-hatched_skull-view"]
    (tmp_path / "bad.toml").write_text("scans = ['nothing/*.mha']\n")
    with pytest.raises(LookError, match="bad.toml: scans: the pattern 'nothing/\\*.mha' matches no file"):
        batch_plan.load_plan(tmp_path / "bad.toml")
    (tmp_path / "bad.toml").write_text("scans = ['a.mhd']\nviews = ['UP']\n")
    with pytest.raises(LookError, match="views: 'UP' is not one of"):
        batch_plan.load_plan(tmp_path / "bad.toml")
    (tmp_path / "bad.toml").write_text("scans = ['a.mhd']\nworkres = 2\n")
    with pytest.raises(LookError, match="unknown key.*'workres'"):
        batch_plan.load_plan(tmp_path / "bad.toml")


def test_a_jobs_content_key_follows_its_look_and_view(tmp_path):
    shutil.copy(HEAD_SMALL, tmp_path / "a.mhd")
    (tmp_path / "plan.toml").write_text(f"scans = ['a.mhd']\nlooks = {LOOKS!r}\nviews = ['LEFT', 'ANTERIOR']\n")

    def keys(plan):
        return [batch_plan.content_key(j, batch_plan.illustration(j, plan.overrides())) for j in plan.jobs]

    plan = batch_plan.load_plan(tmp_path / "plan.toml")
    assert len(plan.jobs) == 4 and len({j.output for j in plan.jobs}) == 4
    first = keys(plan)
    assert len(set(first)) == 4, "every image its own key"
    assert keys(batch_plan.load_plan(tmp_path / "plan.toml")) == first, "the same plan, the same keys: a rerun skips"
    (tmp_path / "plan.toml").write_text(
        f"scans = ['a.mhd']\nlooks = {LOOKS!r}\nviews = ['LEFT', 'ANTERIOR']\nsize = [64, 64]\n"
    )
    assert not set(keys(batch_plan.load_plan(tmp_path / "plan.toml"))) & set(first), "another size, other images"
