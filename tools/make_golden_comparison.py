# SPDX-License-Identifier: GPL-3.0-or-later
"""A before / after / difference sheet of the golden frames, for the note that regenerates them:

    git show HEAD:tests/golden/cycles_none.png > ...   # or: git worktree / a copy of the old folder
    python tools/make_golden_comparison.py OLD_DIR tests/golden docs/goldens_NAME.png

One row per golden PNG present in both folders: the old frame, the new one (both over a mid grey, so
transparency shows), and their absolute RGBA difference times 4. Prints each frame's share of pixels
beyond the golden test's tolerance (a channel off by more than 4/255).
"""

from __future__ import annotations

import os
import sys

import numpy as np
from PIL import Image, ImageDraw


def _over_grey(img: Image.Image) -> Image.Image:
    grey = Image.new("RGBA", img.size, (128, 128, 128, 255))
    return Image.alpha_composite(grey, img.convert("RGBA")).convert("RGB")


def main(old_dir: str, new_dir: str, out: str) -> int:
    names = sorted(n for n in os.listdir(new_dir) if n.endswith(".png") and os.path.isfile(os.path.join(old_dir, n)))
    if not names:
        print(f"{old_dir}, {new_dir}: no golden PNG in both", file=sys.stderr)
        return 1
    rows = []
    for n in names:
        a = Image.open(os.path.join(old_dir, n)).convert("RGBA")
        b = Image.open(os.path.join(new_dir, n)).convert("RGBA")
        da, db = np.asarray(a, np.int16), np.asarray(b, np.int16)
        diff = np.abs(da - db)
        share = float((diff.max(axis=2) > 4).mean()) if da.shape == db.shape else 1.0
        print(f"{n}: {100 * share:.1f}% of the pixels beyond 4/255")
        d = Image.fromarray(np.clip(diff[..., :3].max(axis=2, keepdims=True).repeat(3, 2) * 4, 0, 255).astype(np.uint8))
        rows.append((n, _over_grey(a), _over_grey(b), d.resize(a.size)))
    w, h = rows[0][1].size
    label = 14
    sheet = Image.new("RGB", (3 * w, len(rows) * (h + label)), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    for k, (n, a, b, d) in enumerate(rows):
        y = k * (h + label)
        draw.text((2, y), f"{n}: before / after / |difference| x 4", fill=(0, 0, 0))
        for j, im in enumerate((a, b, d)):
            sheet.paste(im.resize((w, h)), (j * w, y + label))
    sheet.save(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(*sys.argv[1:]))
