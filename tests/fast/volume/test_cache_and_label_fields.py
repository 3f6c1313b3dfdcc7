# SPDX-License-Identifier: GPL-3.0-or-later
"""Without Blender: the import cache's key follows the scan's files and the settings (a detached
header's data file too), and the label grids' fields are smooth memberships of their labels, laid out
three to a grid."""

from __future__ import annotations

import os

import numpy as np
from support.paths import copy_sample

from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.volume import label_grids, pipeline


def test_the_cache_key_follows_the_data_file_and_the_settings(tmp_path):
    src = copy_sample(tmp_path)
    head = str(src / "headsq.mhd")
    assert [p.name for p in pipeline.source_files(src / "headsq.mhd")] == ["headsq.mhd", "headsq.raw"]
    key = pipeline.cache_key(head, ImportSettings())
    assert pipeline.cache_key(head, ImportSettings()) == key
    assert pipeline.cache_key(head, ImportSettings(orientation="LPI")) != key
    st = os.stat(src / "headsq.raw")
    os.utime(src / "headsq.raw", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # the data file changed
    assert pipeline.cache_key(head, ImportSettings()) != key
    vdb, meta = pipeline.cache_paths(head, ImportSettings(), str(tmp_path / "cache"))
    assert os.path.basename(vdb).startswith("headsq-") and vdb.endswith(".vdb") and meta.endswith(".json")


def test_a_membership_is_one_inside_its_labels_and_fades_out_smoothly():
    ids = np.zeros((20, 20, 20), np.int32)
    ids[5:15, 5:15, 5:15] = 3
    ids[0:3, 0:3, 0:3] = 7
    field = label_grids.membership(ids, label_grids.Slot("member", (3,)), (1.0, 1.0, 1.0))
    assert field.dtype == np.float32 and field[10, 10, 10] > 0.99 and field[1, 1, 1] == 0.0
    edge = field[10, 10, 3:8]
    assert (np.diff(edge) > 0).all() and 0.2 < field[10, 10, 5] < 0.8, "a smooth rise across the boundary"
    ghost = label_grids.membership(ids, label_grids.Slot("ghost", (3,), 4.0), (1.0, 1.0, 1.0))
    assert ghost[10, 10, 2] == 1.0 and ghost[10, 10, 0] < 1.0, "1 up to the radius, fading beyond"


def test_slots_are_laid_out_three_to_a_grid():
    roles = {f"r{i}": label_grids.Slot("member", (i,)) for i in range(1, 5)}
    key, where = label_grids.layout(roles)
    grids = label_grids.grid_slots(roles, where)
    assert sorted(len(v) for v in grids.values()) == [1, 3] and all(g.startswith(f"labels_{key}_") for g in grids)
    assert label_grids.layout(dict(reversed(list(roles.items()))))[0] == key, "the order of roles does not matter"
