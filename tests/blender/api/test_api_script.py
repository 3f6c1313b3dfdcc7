# SPDX-License-Identifier: GPL-3.0-or-later
"""The scripting API as a user's script calls it: a script file in a folder of its own (not the
repository), the repository on PYTHONPATH, a fresh Python with the bpy module. It imports the bundled
small CT head, loads a shipped look, renders 64x64 and saves the look; the image and the look file are
what a user would check."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
from PIL import Image
from support.paths import ROOT

from npr_anatomy_addon.look import config_files

SCRIPT = textwrap.dedent("""
    import sys
    from npr_anatomy_addon import api

    obj = api.import_scan(api.sample_path("CT_HEAD_SMALL"), cache_dir=sys.argv[1])
    ill = api.load_look(sys.argv[2])
    api.apply_look(obj, ill)
    written = api.render(obj, "head.png", camera=ill.camera, size=(64, 64))
    api.save_look("my_look.toml", obj)
    print("wrote", *written)
""")


def test_a_script_outside_the_repository_imports_renders_and_saves_a_look(tmp_path):
    work = tmp_path / "my project"
    work.mkdir()
    (work / "figure.py").write_text(SCRIPT)
    look = os.path.join(ROOT, "sample_configs", "hatched_skull.toml")
    env = dict(os.environ, PYTHONPATH=ROOT)
    r = subprocess.run(
        [sys.executable, "figure.py", str(tmp_path / "cache"), look],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"wrote {work / 'head.png'}" in r.stdout
    img = np.asarray(Image.open(work / "head.png").convert("RGBA")).astype(float)
    assert img.shape == (64, 64, 4)
    drawn = img[..., 3] > 10
    assert 0.05 < drawn.mean() < 0.9, "the head is in the picture, not the whole frame"
    rows, cols = np.nonzero(drawn)
    assert abs(rows.mean() - 32) < 14 and abs(cols.mean() - 32) < 14, "framed in the middle"
    saved = config_files.load(str(work / "my_look.toml"), need_scan=False)
    shipped = config_files.load(look, need_scan=False)
    assert saved.look.levels[0].shading == shipped.look.levels[0].shading == "HATCHING"
    assert saved.camera == shipped.camera and not saved.scan, "portable: the look, its camera, no scan"
