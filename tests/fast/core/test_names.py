# SPDX-License-Identifier: GPL-3.0-or-later
"""Output names from input paths: the scan's stem, kept apart where two folders hold one file name."""

from __future__ import annotations

import os

from npr_anatomy_addon.core.names import stem, unique_stems


def test_stem_drops_scan_and_look_extensions_and_odd_characters():
    assert stem("/data/p1/CT.nii.gz") == "CT"
    assert stem("look.toml") == "look"
    assert stem("/data/series 7/") == "series_7"  # a DICOM folder keeps its name
    assert stem("/data/a.b.nrrd") == "a.b"


def test_scans_of_one_name_in_two_folders_get_two_names_and_others_keep_theirs(tmp_path):
    a, b, c = str(tmp_path / "p1" / "CT.nii.gz"), str(tmp_path / "p2" / "CT.nii.gz"), str(tmp_path / "MR.nii")
    names = unique_stems([a, b, c, a])
    assert names[c] == "MR"
    assert names[a] != names[b] and names[a].startswith("CT_") and names[b].startswith("CT_")
    # the same scan always gets the same name, also given relatively or with another companion
    rel = os.path.relpath(a)
    assert unique_stems([rel, str(tmp_path / "p3" / "CT.nii.gz")])[rel] == names[a]
    assert unique_stems([a]) == {a: "CT"}
