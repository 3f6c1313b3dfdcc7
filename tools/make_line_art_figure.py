# SPDX-License-Identifier: GPL-3.0-or-later
"""The README's line-art figure: a PNG beside its SVG as a browser draws it, the SVG's layers named.

    python bench/bench_line_art.py --keep /tmp/la      # the CT head at 1024² (head.png, head.svg)
    python tools/make_line_art_figure.py /tmp/la/head.png /tmp/la/head.svg docs/line_art.png

The SVG is drawn by headless Chromium when it is installed (Debian: chromium-headless-shell), else by
cairosvg; both over white.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

from PIL import Image, ImageDraw

INK = "{http://www.inkscape.org/namespaces/inkscape}"


def draw_svg(svg: str, size: tuple) -> Image.Image:
    exe = shutil.which("chromium-headless-shell") or shutil.which("chromium")
    if exe:
        with tempfile.TemporaryDirectory() as tmp:
            shot = f"{tmp}/shot.png"
            subprocess.run(
                [
                    exe,
                    "--headless",
                    "--no-sandbox",
                    "--disable-gpu",
                    "--hide-scrollbars",
                    f"--screenshot={shot}",
                    f"--window-size={size[0]},{size[1]}",
                    f"file://{svg}",
                ],
                check=True,
                capture_output=True,
                timeout=120,
            )
            return Image.open(shot).convert("RGB")
    import cairosvg

    png = cairosvg.svg2png(url=svg, output_width=size[0], output_height=size[1], background_color="white")
    return Image.open(io.BytesIO(png)).convert("RGB")


def main(png: str, svg: str, out: str, tile: int = 512) -> None:
    raster = Image.open(png).convert("RGBA")
    white = Image.new("RGBA", raster.size, (255, 255, 255, 255))
    left = Image.alpha_composite(white, raster).convert("RGB").resize((tile, tile), Image.LANCZOS)
    right = draw_svg(svg, raster.size).resize((tile, tile), Image.LANCZOS)
    layers = [g.get(INK + "label") for g in ET.parse(svg).getroot() if g.get(INK + "groupmode") == "layer"]
    sheet = Image.new("RGB", (2 * tile, tile + 24), (38, 40, 46))
    sheet.paste(left, (0, 0))
    sheet.paste(right, (tile, 0))
    draw = ImageDraw.Draw(sheet)
    draw.text((6, tile + 5), "PNG (Cycles)", fill=(225, 225, 225))
    draw.text(
        (tile + 6, tile + 5),
        "SVG in a browser: layers " + ", ".join(reversed(layers)) + " (top first)",
        fill=(225, 225, 225),
    )
    sheet.save(out, optimize=True)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:4])
