# SPDX-License-Identifier: GPL-3.0-or-later
"""Plates on paper: one to four views of one look laid out on a page (A4, A3, Letter; portrait or
landscape), each with its labels, a scale bar and a caption, as an SVG sized in millimetres (each view's
line-art SVG nested in it: the raster embedded as a PNG image, the strokes and labels as vectors), a PNG at
the print resolution and a PDF (both by Cairo, through cairosvg).

The layout is plain arithmetic on the page (no layout library places a few boxes and captions); the views
are the line art's own SVGs (``line_art``), their ids prefixed per view so that the page's stay unique.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from typing import Any, Callable

from ..core.errors import NprAnatomyError
from ..core.files import replaced_atomically

PAPERS = {"A4": (210.0, 297.0), "A3": (297.0, 420.0), "LETTER": (215.9, 279.4)}  # portrait, mm
ORIENTATIONS = ("portrait", "landscape")
MARGIN_MM = 12.0  # the page's margin on every side
CAPTION_MM = 9.0  # the plate's caption, at the bottom
GUTTER_MM = 6.0  # between views
VIEW_CAPTION_MM = 7.0  # under each view: its name and scale bar
FONT = "DejaVu Sans, Arial, Helvetica, sans-serif"
SVG = "http://www.w3.org/2000/svg"
MAX_VIEWS = 4


def paper_mm(paper: str, orientation: str = "portrait") -> tuple:
    """(width, height) of the paper in mm."""
    if paper.upper() not in PAPERS:
        raise NprAnatomyError(f"paper {paper!r}: expected one of {', '.join(PAPERS)}")
    if orientation not in ORIENTATIONS:
        raise NprAnatomyError(f"orientation {orientation!r}: expected portrait or landscape")
    w, h = PAPERS[paper.upper()]
    return (h, w) if orientation == "landscape" else (w, h)


def layout(count: int, page: tuple) -> list:
    """The views' image boxes (x, y, w, h) in mm on a page of ``page`` mm: a grid of ``count`` (1-4) cells
    inside the margins, above the caption, chosen so that the cells are as large as they can be."""
    if not 1 <= count <= MAX_VIEWS:
        raise NprAnatomyError(f"views: {count} given, a plate holds 1 to {MAX_VIEWS}")
    w = page[0] - 2 * MARGIN_MM
    h = page[1] - 2 * MARGIN_MM - CAPTION_MM

    def cell(cols: int) -> tuple:
        rows = math.ceil(count / cols)
        return ((w - (cols - 1) * GUTTER_MM) / cols, (h - (rows - 1) * GUTTER_MM) / rows - VIEW_CAPTION_MM)

    cols = max(range(1, count + 1), key=lambda c: min(cell(c)))
    cw, ch = cell(cols)
    return [
        (
            MARGIN_MM + (k % cols) * (cw + GUTTER_MM),
            MARGIN_MM + (k // cols) * (ch + VIEW_CAPTION_MM + GUTTER_MM),
            cw,
            ch,
        )
        for k in range(count)
    ]


def pixels(box: tuple, dpi: float) -> tuple:
    """A box's (width, height) in pixels at ``dpi``."""
    return (max(8, round(box[2] / 25.4 * dpi)), max(8, round(box[3] / 25.4 * dpi)))


@dataclasses.dataclass
class View:
    """One rendered view of a plate: its box (mm), its line-art SVG, caption, and scale (pixels per mm of the
    subject at its centre, the scale bar's length in mm)."""

    box: tuple
    svg: str
    caption: str
    px_per_mm: float = 0.0
    bar_mm: float = 0.0
    width_px: int = 1


def _el(parent: Any, tag: str, **attrs: Any) -> Any:
    return ET.SubElement(parent, f"{{{SVG}}}{tag}", {k.replace("_", "-"): str(v) for k, v in attrs.items()})


def _nested(parent: Any, view: View, prefix: str) -> None:
    """The view's SVG inside its box, its ids (and references to them) prefixed."""
    root = ET.parse(view.svg).getroot()
    x, y, w, h = view.box
    # overflow visible: a label's text may run past the view's box where a reader's font is wider than ours
    root.attrib.update(
        {"x": f"{x:.3f}", "y": f"{y:.3f}", "width": f"{w:.3f}", "height": f"{h:.3f}", "overflow": "visible"}
    )
    for el in root.iter():
        if "id" in el.attrib:
            el.attrib["id"] = prefix + el.attrib["id"]
    parent.append(root)


def _scale_bar(parent: Any, view: View) -> None:
    x, y, w, h = view.box
    base = y + h + VIEW_CAPTION_MM * 0.55
    _el(
        parent, "text", x=f"{x:.3f}", y=f"{base:.3f}", font_family=FONT, font_size="3.2", fill="#222"
    ).text = view.caption
    if view.bar_mm and view.px_per_mm:
        length = view.bar_mm * view.px_per_mm * w / view.width_px  # on paper, in mm
        x1 = x + w
        _el(
            parent,
            "rect",
            x=f"{x1 - length:.3f}",
            y=f"{base - 1.6:.3f}",
            width=f"{length:.3f}",
            height="1.0",
            fill="#222",
        )
        _el(
            parent,
            "text",
            x=f"{x1 - length - 1.5:.3f}",
            y=f"{base:.3f}",
            font_family=FONT,
            font_size="3.0",
            fill="#222",
            text_anchor="end",
        ).text = f"{view.bar_mm:g} mm"


def write_svg(path: str, page: tuple, views: list, caption: str) -> str:
    """The plate's SVG at ``path``: ``page`` (w, h) mm, 1 user unit = 1 mm, white paper."""
    ET.register_namespace("", SVG)
    ET.register_namespace("xlink", "http://www.w3.org/1999/xlink")
    ET.register_namespace("inkscape", "http://www.inkscape.org/namespaces/inkscape")
    w, h = page
    root = ET.Element(
        f"{{{SVG}}}svg", {"version": "1.1", "width": f"{w:g}mm", "height": f"{h:g}mm", "viewBox": f"0 0 {w:g} {h:g}"}
    )
    _el(root, "title").text = caption
    _el(root, "rect", x=0, y=0, width=f"{w:g}", height=f"{h:g}", fill="#ffffff", id="paper")
    for k, view in enumerate(views, 1):
        g = _el(root, "g", id=f"view{k}")
        _nested(g, view, f"view{k}-")
        _scale_bar(g, view)
    _el(
        root,
        "text",
        x=f"{MARGIN_MM:g}",
        y=f"{h - MARGIN_MM:.3f}",
        font_family=FONT,
        font_size="4.2",
        fill="#111",
        id="caption",
    ).text = caption
    tree = ET.ElementTree(root)
    ET.indent(tree)
    with replaced_atomically(path) as tmp:
        tree.write(tmp, encoding="utf-8", xml_declaration=True)
    return path


def write_png_pdf(svg: str, dpi: float) -> tuple:
    """(the PNG at ``dpi``, the PDF) beside ``svg``, rendered by Cairo; the PDF is None (and the reason
    printed) where Cairo's library is missing."""
    png, pdf = (os.path.splitext(svg)[0] + ext for ext in (".png", ".pdf"))
    try:
        # cairosvg loads the Cairo library when imported: only plates need it
        import cairosvg
    except (ImportError, OSError) as exc:
        print(f"note: {svg}: no PNG or PDF of the plate: Cairo is not available ({exc})")
        return None, None
    with replaced_atomically(png, ".png") as tmp:
        cairosvg.svg2png(url=svg, write_to=tmp, dpi=dpi)
    with replaced_atomically(pdf, ".pdf") as tmp:
        cairosvg.svg2pdf(url=svg, write_to=tmp, dpi=dpi)
    return png, pdf


def check(count: int, svg_path: str, paper: str, orientation: str) -> tuple:
    """The page (w, h) mm of a plate of ``count`` views at ``svg_path``: NprAnatomyError, in words, when any
    of them is wrong (before anything renders)."""
    if not os.fspath(svg_path).lower().endswith(".svg"):
        raise NprAnatomyError(f"{svg_path}: the plate is an SVG (its PNG and PDF go beside it)")
    page = paper_mm(paper, orientation)
    layout(count, page)
    return page


class PlateJob:
    """A plate rendered one view per ``step()`` (the panel's job runs a step per timer tick), then laid out:
    the last step writes the SVG, its PNG and its PDF. ``written``: the files, once ``finished``."""

    def __init__(
        self,
        ill: Any,
        views: list,
        svg_path: str,
        paper: str = "A4",
        orientation: str = "portrait",
        dpi: float = 300.0,
        caption: str = "",
    ) -> None:
        self.page = check(len(views), svg_path, paper, orientation)
        self.boxes = layout(len(views), self.page)
        self.ill, self.views, self.svg, self.dpi, self.caption = ill, views, svg_path, float(dpi), caption
        self.done: list = []
        self.written: list = []
        self._tmp = tempfile.TemporaryDirectory(prefix="npr-plate-", dir=os.path.dirname(os.path.abspath(svg_path)))

    @property
    def total(self) -> int:
        return len(self.views) + 1

    @property
    def finished(self) -> bool:
        return bool(self.written)

    def step(self, scene: Any, obj: Any) -> str:
        """Render the next view, or (all rendered) write the plate; returns what was done."""
        # the render stages import bpy; this module's layout and writing do not (the fast tests use them)
        from . import marks, render_outputs

        k = len(self.done)
        if k == len(self.views):
            write_svg(self.svg, self.page, self.done, self.caption)
            self._tmp.cleanup()
            png, pdf = write_png_pdf(self.svg, self.dpi)
            self.written = [p for p in (self.svg, png, pdf) if p]
            return self.svg
        view, box = self.views[k], self.boxes[k]
        size = pixels(box, self.dpi)
        out = dataclasses.replace(
            self.ill.output,
            size=list(size),
            dpi=self.dpi,
            svg=True,
            svg_raster=True,
            svg_regions=False,
            scale_bar=False,
            orientation_marker=False,
            exr=False,
            turntable=0,
        )
        made = dataclasses.replace(self.ill, camera=dataclasses.replace(self.ill.camera, view=view), output=out)
        png = os.path.join(self._tmp.name, f"{view.lower()}.png")
        render_outputs.render_outputs(scene, obj, made, png, reuse=k > 0)
        ann = marks.plan(scene, obj, dataclasses.replace(out, scale_bar=True))
        self.done.append(
            View(
                box,
                render_outputs.svg_path(png),
                view.capitalize(),
                ann.px_per_mm if ann else 0.0,
                ann.bar_mm if ann else 0.0,
                size[0],
            )
        )
        return view

    def cancel(self) -> None:
        self._tmp.cleanup()


def render_plate(scene: Any, obj: Any, job: PlateJob, progress: Callable | None = None) -> list:
    """Every step of ``job``; returns the files written. ``progress(done, total, what)``."""
    try:
        while not job.finished:
            what = job.step(scene, obj)
            if progress:
                progress(len(job.done) + job.finished, job.total, what)
    finally:
        job.cancel()
    return job.written
