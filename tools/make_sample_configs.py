# SPDX-License-Identifier: GPL-3.0-or-later
"""Write sample_configs/*.toml: the dissertation's looks, as short look files (only what differs
from the default look; no scan).

    python tools/make_sample_configs.py
"""

from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from npr_anatomy_addon.config import save
from npr_anatomy_addon.gallery import _look
from npr_anatomy_addon.illustration import Illustration
from npr_anatomy_addon.look import Look

OUT = os.path.join(ROOT, "sample_configs")


def looks():
    hatched = _look("HATCHING", True)
    hatched.levels[0].hatching.spacing = 5.0
    outlined = Look()     # beyond the dissertation: image-space outline of the bone, abstracted skin
    outlined.post.edges.method, outlined.post.edges.source, outlined.post.edges.threshold = "SOBEL", "FOCUS_MASK", 0.2
    outlined.post.abstraction.method, outlined.post.abstraction.where = "KUWAHARA", "CONTEXT"
    return {
        "focus_context_skull": Look().validate(),
        "toon_bone": _look("TOON", True, tf__opacity=0.0),
        "two_tone_head": _look("TWO_TONE", True, skin="TWO_TONE"),
        "hatched_skull": hatched,
        "xtoon_skin_opacity_0.02": _look("PHONG", True, skin="XTOON", tf__opacity=0.02),
        "xtoon_skin_opacity_0.08": _look("PHONG", True, skin="XTOON", tf__opacity=0.08),
        "xtoon_skin_opacity_0.25": _look("PHONG", True, skin="XTOON", tf__opacity=0.25),
        "phong_bone_xtoon_skin": _look("PHONG", True, skin="XTOON"),
        "outlined_skull_abstract_skin": outlined.validate(),
    }


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, look in looks().items():
        # a look file: no [scan] (the scan and its import settings belong to the scan, not the look)
        print("wrote", save(Illustration(look=look), os.path.join(OUT, f"{name}.toml")))


if __name__ == "__main__":
    main()
