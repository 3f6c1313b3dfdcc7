# SPDX-License-Identifier: GPL-3.0-or-later
"""An illustration: one scan (path and import settings), a look, a camera and the outputs."""

from __future__ import annotations

from dataclasses import dataclass

from ..io.import_settings import ImportSettings
from ..siblings import schema
from .model import Look

LookError = schema.LookError
VIEWS = ("ANTERIOR", "POSTERIOR", "LEFT", "RIGHT", "SUPERIOR", "INFERIOR")


@dataclass
class Camera(schema.Settings):
    """A view preset, then an orbit around the scan (degrees), a zoom (2 = twice as close) and the share of
    the frame the visible subject fills."""

    view: str = schema.choice("ANTERIOR", VIEWS, "Where the camera looks from (patient directions)")
    azimuth: float = schema.num(
        0.0,
        -360.0,
        360.0,
        "Orbit about the body axis from the view preset, degrees (positive towards the patient's left)",
    )
    elevation: float = schema.num(0.0, -89.0, 89.0, "Orbit upwards from the view preset, degrees")
    zoom: float = schema.num(1.0, 0.1, 20.0, "2 = twice as close", soft=(0.3, 5.0))
    fill: float = schema.num(
        0.9,
        0.0,
        1.0,
        "Share of the frame's smaller side the visible subject fills, centred "
        "(what the look shows, beside the label columns); 0: the scan's whole tissue box",
        label="Fill",
    )


LABEL_SIDES = ("AUTO", "LEFT", "RIGHT")


@dataclass
class LabelText(schema.Settings):
    """One structure's label: its text and column, or not labelled."""

    name: str = schema.text(
        "",
        "The structure: a name in the label map, a level's name, or an empty's name after "
        "'label:' (a glob pattern such as rib_* matches several)",
    )
    text: str = schema.text("", "The text written (empty: the structure's name)")
    side: str = schema.choice("AUTO", LABEL_SIDES, "The column the label goes in (AUTO: the labels' setting)")
    show: bool = schema.flag(True, "Label this structure")


@dataclass
class Labels(schema.Settings):
    """The visible structures named in columns beside the subject, with leader lines (PNG and SVG):
    a label map's labels, the levels of a density look, and the scene's empties named ``label: NAME``."""

    enabled: bool = schema.flag(
        False,
        "Name the visible structures in columns beside the subject, with leader lines, in the PNG and the SVG",
        label="Labels",
    )
    side: str = schema.choice(
        "AUTO", LABEL_SIDES, "The labels' column (AUTO: the side of the subject each structure is on)"
    )
    font_size: float = schema.num(8.0, 2.0, 72.0, "Label text size in points at the output's print resolution")
    items: list = schema.items(
        LabelText, lo=0, hi=256, key="name", doc="Per structure: its text, its column, or not labelled"
    )


@dataclass
class Output(schema.Settings):
    """Image size, print resolution and background ("TRANSPARENT" or an (r, g, b) colour), and the
    extra outputs: ``exr`` = also a multilayer EXR (beauty, focus, context, one layer per level, depth) beside the PNG;
    ``svg`` = also the line art (``line_art``: a layered SVG of each level's regions and line strokes), with
    the raster embedded at the bottom when ``svg_raster`` is on; ``labels``: structure names with leader lines;
    ``turntable`` = that many frames orbiting the scan (numbered PNGs) instead of one image, with an
    animated GIF preview when ``preview`` is on."""

    size: list = schema.image_size(lambda: [1024, 1024])
    dpi: float = schema.num(300.0, 1.0, 10000.0, "Print resolution stored in the image", soft=(72.0, 1200.0))
    background: object = schema.background()
    exr: bool = schema.flag(
        False,
        "Also write a multilayer EXR: beauty, focus level only, context levels only, each level alone, depth",
        label="Multilayer EXR",
    )
    svg: bool = schema.flag(
        False,
        "Also write the line art: a layered SVG of each level's visible regions and "
        "contour lines (strokes) beside the PNG, for a vector program",
        label="Line art (SVG)",
    )
    svg_raster: bool = schema.flag(
        False,
        "Embed the raster image in the SVG's bottom layer (a complete illustration in one file)",
        label="SVG with the raster",
    )
    svg_regions: bool = schema.flag(
        True,
        "Draw each level's visible area as a fill beneath its lines in the SVG (translucent as the level shows)",
        label="SVG regions",
    )
    svg_varying_width: bool = schema.flag(
        False,
        "Strokes of varying width in the SVG (a stroke whose line thickens is drawn in runs of their own width)",
        label="Varying width",
    )
    labels: Labels = schema.nested(Labels, doc="Labels with leader lines")
    turntable: int = schema.integer(
        0, 0, 3600, "Frames of a turntable orbiting the scan (numbered PNGs); 0 = one image", label="Turntable frames"
    )
    preview: bool = schema.flag(True, "With a turntable, also write an animated GIF preview", label="GIF preview")
    scale_bar: bool = schema.flag(
        False, "Draw a scale bar in real millimetres (at the scan's centre) in the image's bottom left corner"
    )
    orientation_marker: bool = schema.flag(
        False, "Draw which way the patient's L/R, A/P and S/I point, in the image's bottom right corner"
    )
    record_scan_path: bool = schema.flag(
        False,
        "Record the full paths of the scan and of the look's images in "
        "the PNG's metadata (off: file names only, so a shared image does "
        "not reveal your folders)",
        label="Record scan path",
    )


@dataclass
class Illustration(schema.Settings):
    scan: str = schema.text("", "The scan file or DICOM folder (absolute after loading)")
    import_settings: ImportSettings = schema.nested(ImportSettings, doc="How the scan is imported", where="scan.import")
    look: Look = schema.nested(Look, doc="The look")
    camera: Camera = schema.nested(Camera, doc="The view")
    output: Output = schema.nested(Output, doc="Image size and extra outputs")
    labels: str = schema.text(
        "",
        "The scan's segmentation: a label map file (names from the JSON beside it or a "
        ".seg.nrrd header) or a folder of masks (absolute after loading)",
    )

    def validate(self, need_scan: bool = True) -> Illustration:
        if not isinstance(self.scan, str) or (need_scan and not self.scan):
            raise LookError(
                "scan.path: missing: a look file has no [scan]; name the scan to render with --scan PATH, "
                'or add [scan] path = "..." (a scan file or DICOM folder)'
            )
        return schema.validate(self)
