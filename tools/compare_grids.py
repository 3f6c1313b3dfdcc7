# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare the grids of two .vdb files an import wrote: ``python tools/compare_grids.py A.vdb B.vdb``.

For a change to the import that must not change its result: per grid, whether the active voxels are the
same, whether the values are bit-identical, and otherwise the largest difference in half-float steps (one
step: the spacing of half floats at the larger of the two values; the normal grid is saved as half
floats). Exits 1 when the active voxels differ or a value differs by more than ``--steps`` steps
(default 2: one rounding on each side, as between a value rounded once and the same value rounded twice).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from npr_anatomy_addon.volume.vdb_grids import read_active  # noqa: E402  (after the path)


def half_steps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| in half-float steps at max(|a|, |b|) (subnormal halves: the smallest step)."""
    big = np.maximum(np.abs(a), np.abs(b)).astype(np.float64)
    step = np.exp2(np.floor(np.log2(np.maximum(big, 2.0**-14))) - 10)
    return np.abs(a.astype(np.float64) - b) / step


def compare(path_a: str, path_b: str, steps: float = 2.0) -> list:
    """One line per grid; the first word is OK or DIFFERENT."""
    a, b = read_active(path_a)[0], read_active(path_b)[0]
    lines = []
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            lines.append(f"DIFFERENT {name}: only in {path_a if name in a else path_b}")
            continue
        (va, na, la, _), (vb, nb, lb, _) = a[name], b[name]
        if (na, la, va.shape) != (nb, lb, vb.shape):
            lines.append(f"DIFFERENT {name}: active voxels {na} at {la} {va.shape} vs {nb} at {lb} {vb.shape}")
            continue
        same = int(np.count_nonzero(va == vb))
        worst = float(half_steps(va, vb).max()) if same < va.size else 0.0
        word = "OK" if worst <= steps else "DIFFERENT"
        lines.append(
            f"{word} {name}: {na} active voxels, {same}/{va.size} values bit-identical, largest "
            f"difference {worst:.2f} half-float steps, {float(np.abs(va - vb).max()):.3g} absolute"
        )
    return lines


def main(argv: list | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--steps", type=float, default=2.0, help="largest difference allowed, in half-float steps")
    args = ap.parse_args(argv)
    lines = compare(args.a, args.b, args.steps)
    print("\n".join(lines))
    return 0 if all(line.startswith("OK") for line in lines) else 1


if __name__ == "__main__":
    sys.exit(main())
