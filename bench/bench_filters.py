# SPDX-License-Identifier: GPL-3.0-or-later
"""3D filter benchmark: ``python bench/bench_filters.py`` — time per filter and radius on CThead's density.

Target (2 cores): 3D Kuwahara radius 2 on CThead in <= 10 s.
"""

from __future__ import annotations

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def main():
    from npr_anatomy_addon.io.import_settings import ImportSettings
    from npr_anatomy_addon.io.readers import read_scan
    from npr_anatomy_addon.io.samples import SAMPLES
    from npr_anatomy_addon.volume import filters3d
    from npr_anatomy_addon.volume.normalise import compute_grids

    s = SAMPLES["CT_HEAD"]
    density = compute_grids(read_scan(s.path), ImportSettings()).density
    print(f"CThead density {density.shape[::-1]} (x, y, z)")
    for name, fn, radii in (
        ("box", filters3d.box, (1, 2, 3)),
        ("kuwahara", filters3d.kuwahara, (1, 2, 3)),
        ("bilateral", lambda v, r: filters3d.bilateral(v, float(r), 0.08), (1, 2)),
    ):
        for r in radii:
            t = time.perf_counter()
            fn(density, r)
            print(f"{name:10} radius {r}: {time.perf_counter() - t:6.2f} s", flush=True)


if __name__ == "__main__":
    main()
