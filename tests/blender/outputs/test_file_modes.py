# SPDX-License-Identifier: GPL-3.0-or-later
"""Every file the add-on writes gets the user's umask (0644 under umask 022, 0640 under 027), as any
program's files do: a figure in a shared folder, or written by a cluster worker, is readable by
colleagues. A real render with each output kind, the grid cache, a look file and a batch summary."""

from __future__ import annotations

import os
import stat

import pytest
from PIL import Image
from support.paths import HEAD_SMALL

from npr_anatomy_addon.__main__ import main
from npr_anatomy_addon.batch import runner as batch
from npr_anatomy_addon.core.files import new_file_beside, replaced_atomically
from npr_anatomy_addon.io.import_settings import ImportSettings
from npr_anatomy_addon.look import config_files as config
from npr_anatomy_addon.look.illustration import Illustration
from npr_anatomy_addon.look.model import Look


def _modes(folder) -> dict:
    out = {}
    for dirpath, _, names in os.walk(folder):
        for n in names:
            p = os.path.join(dirpath, n)
            out[os.path.relpath(p, folder)] = stat.S_IMODE(os.stat(p).st_mode)
    return out


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_every_output_gets_the_users_umask(tmp_path, umask, capsys):
    old = os.umask(umask)
    try:
        out, cache = tmp_path / "out", tmp_path / "cache"
        look = tmp_path / "look.toml"
        config.save(Illustration("", ImportSettings(), Look()), str(look))
        assert (
            main(
                [
                    "render",
                    str(look),
                    "--scan",
                    HEAD_SMALL,
                    "--size",
                    "48",
                    "--quality",
                    "DRAFT",
                    "--exr",
                    "--svg",
                    "--turntable",
                    "2",
                    "--output",
                    str(out),
                    "--cache-dir",
                    str(cache),
                ]
            )
            == 0
        ), capsys.readouterr().err
        pngs = sorted(str(p) for p in out.glob("*.png"))
        assert Image.open(pngs[0]).size == (48, 48), "--size N: a square"
        batch.write_summary(
            str(out), {"results": [{"name": os.path.basename(p), "output": p, "status": "done"} for p in pngs]}
        )
        with replaced_atomically(str(tmp_path / "plain.txt")) as tmp, open(tmp, "w") as fh:
            fh.write("x")
        os.unlink(new_file_beside(str(tmp_path / "x")))
    finally:
        os.umask(old)
    modes = _modes(tmp_path)
    kinds = {os.path.splitext(n)[1] for n in modes}
    assert {".png", ".exr", ".svg", ".gif", ".toml", ".csv", ".json", ".vdb", ".txt"} <= kinds, sorted(modes)
    want = 0o666 & ~umask
    assert {n: oct(m) for n, m in modes.items() if m != want} == {}, f"all {oct(want)}"
    assert not [n for n in modes if os.path.basename(n).startswith(".npr-anatomy-")], "no temporaries left"
