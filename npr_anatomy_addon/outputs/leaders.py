# SPDX-License-Identifier: GPL-3.0-or-later
"""Labels with leader lines: the visible structures named in columns beside the subject.

Which structure each pixel shows comes from the line art's coverage renders (``line_art``): a level
shows where its coverage is the largest of the levels' (and above its region's threshold); a label
level's pixels are split by the label read at the level's depth (``line_art.label_image``). Each
structure is anchored at the pixel of its largest visible part farthest from that part's edges (the
maximum of its distance map, SimpleITK); empties named ``label: NAME`` are anchored where they project,
when they lie over the subject. The names go in a column left or right of the subject's bounding box
(the canvas is widened where the column needs room), spread so that no two overlap, and the labels
of a column are assigned to its slots so that no two leader lines cross (a crossing pair swaps slots:
each swap shortens the lines' total length, so it ends). No layout library fits pixel anchors and
text columns (graphviz, matplotlib's annotations place no labels), so the layout is written here.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field

import numpy as np
import shapely
import SimpleITK as sitk
from PIL import Image, ImageDraw, ImageFont

from ..core.files import replaced_atomically

MIN_AREA_PX = 12  # a structure showing fewer pixels (at the full size) is too small to point at
GAP_PX = 0.6  # the column's distance from the subject, in font sizes
LINE_SPACING = 1.3  # a label's height in the column, in font sizes
INK = (25, 25, 25, 255)
HALO = (255, 255, 255, 255)


@dataclass
class Label:
    """One label: its structure's name, its text, the anchor (x, y) on the structure (render pixels), its
    column ("LEFT", "RIGHT"; "AUTO" until placed), where the leader meets the column (x, y) and the text's width."""

    name: str
    text: str
    anchor: tuple
    area: float
    side: str = "AUTO"
    port: tuple = (0.0, 0.0)
    width: float = 0.0

    @property
    def leader(self) -> shapely.LineString:
        return shapely.LineString([self.anchor, self.port])

    def box(self, font_px: float) -> tuple:
        """(x0, y0, x1, y1) of the text, in render pixels."""
        x, y = self.port
        pad = 0.3 * font_px
        x0 = x - pad - self.width if self.side == "LEFT" else x + pad
        return (x0, y - 0.5 * font_px, x0 + self.width, y + 0.5 * font_px)


@dataclass
class Layout:
    """The labels of an image ``size`` (w, h) pixels: the canvas is widened by ``left`` and ``right``
    pixels (render pixels keep their coordinates: the canvas spans x from -left to w + right)."""

    size: tuple
    font_px: float
    labels: list = field(default_factory=list)
    left: int = 0
    right: int = 0
    dropped: list = field(default_factory=list)  # names with no room in their column


def font(px: float) -> ImageFont.FreeTypeFont:
    """The shipped label font (Pillow's bundled FreeType font, Aileron) at ``px`` pixels."""
    return ImageFont.load_default(size=max(4, round(px)))


def column_room(texts: list, font_px: float) -> float:
    """Pixels a column of these label texts needs beside the subject (its gap, the text, the margin)."""
    fnt = font(font_px)
    widest = max((fnt.getlength(t.replace("_", " ")) for t in texts), default=0.0)
    return GAP_PX * font_px + widest + 0.8 * font_px if texts else 0.0


def anchor(mask: np.ndarray) -> tuple | None:
    """(x, y, area) of the pixel of ``mask``'s largest connected part farthest from its edges; None
    when that part is smaller than MIN_AREA_PX."""
    if mask.sum() < MIN_AREA_PX:
        return None
    comp = sitk.RelabelComponent(
        sitk.ConnectedComponent(sitk.GetImageFromArray(mask.astype(np.uint8))), sortByObjectSize=True
    )
    largest = sitk.GetArrayFromImage(comp) == 1
    area = int(largest.sum())
    if area < MIN_AREA_PX:
        return None
    # distance to the part's outside, inside it (padded: the image's edge counts as an edge too)
    dist = sitk.GetArrayFromImage(
        sitk.SignedMaurerDistanceMap(
            sitk.GetImageFromArray(np.pad(largest, 1).astype(np.uint8)),
            insideIsPositive=True,
            squaredDistance=False,
            useImageSpacing=False,
            backgroundValue=0,
        )
    )[1:-1, 1:-1]
    r, c = np.unravel_index(np.argmax(np.where(largest, dist, -np.inf)), dist.shape)
    return float(c) + 0.5, float(r) + 0.5, float(area)


def structure_masks(
    names: list, coverages: list, thresholds: list, ids: dict, label_names: dict, label_choice: dict
) -> list:
    """[(name, mask)] of what each pixel shows: level i where its coverage is the largest of the
    levels' and at least ``thresholds[i]``, split by the label read there (``ids[i]``: label id per
    pixel, where the scan has a label map) into the label map's structures; a label level (its ids
    in ``label_choice[i]``) shows only its labels, another level its own name where no label is."""
    stack = np.stack(coverages)
    top = np.argmax(stack, axis=0)
    masks: dict = {}
    for i, (name, cov, thr) in enumerate(zip(names, coverages, thresholds)):
        shows = (top == i) & (cov >= thr) & (thr > 0)
        lids = ids.get(i)
        if lids is None:
            masks[name] = masks.get(name, False) | shows
            continue
        if i not in label_choice:
            masks[name] = masks.get(name, False) | (shows & (lids <= 0))
        wanted = label_choice.get(i)
        for lid in np.unique(lids[shows & (lids > 0)]):
            if wanted is None or int(lid) in wanted:
                key = label_names.get(int(lid), f"label {int(lid)}")
                masks[key] = masks.get(key, False) | (shows & (lids == lid))
    return [(k, m) for k, m in masks.items() if isinstance(m, np.ndarray) and m.any()]


def _settings_for(name: str, items: list):
    """The label settings item of structure ``name`` (exact name first, then a glob pattern)."""
    for it in items:
        if it.name == name:
            return it
    for it in items:
        if any(ch in it.name for ch in "*?[") and fnmatch.fnmatch(name, it.name):
            return it
    return None


def candidates(masks: list, points: list, scale: float, settings) -> list:
    """Labels (not yet placed) of the structures shown (``masks`` at ``scale`` of the image's size)
    and of the placed ``points`` [(name, (x, y))] (image pixels), as the label settings choose."""
    out = []
    for name, mask in masks:
        a = anchor(mask)
        if a is not None and a[2] / scale**2 >= MIN_AREA_PX:
            out.append(Label(name, name, (a[0] / scale, a[1] / scale), a[2] / scale**2))
    out += [Label(name, name, tuple(p), 1e9) for name, p in points]  # placed by hand: kept first
    chosen = []
    for lab in out:
        it = _settings_for(lab.name, settings.items)
        if it is not None and not it.show:
            continue
        lab.text = it.text if it is not None and it.text else lab.name.replace("_", " ")
        side = it.side if it is not None and it.side != "AUTO" else settings.side
        lab.side = side
        chosen.append(lab)
    return chosen


def _slots(ys: list, lh: float, h: float) -> list:
    """Column positions for wanted heights ``ys`` (sorted): at least ``lh`` apart, inside 0..h."""
    out = []
    for y in ys:
        out.append(max(y, lh / 2, out[-1] + lh if out else -np.inf))
    for k in range(len(out) - 1, -1, -1):
        out[k] = min(out[k], h - lh / 2, out[k + 1] - lh if k + 1 < len(out) else np.inf)
    return out


def _uncross(labels: list) -> None:
    """Swap the ports of crossing leaders of one column until none cross."""
    for _ in range(len(labels) ** 2 + 1):
        swapped = False
        for i in range(len(labels)):
            for j in range(i + 1, len(labels)):
                a, b = labels[i], labels[j]
                if a.leader.crosses(b.leader) or a.leader.intersects(b.leader):
                    a.port, b.port = b.port, a.port
                    swapped = True
        if not swapped:
            return


def _sides(labels: list, mid: float, capacity: int) -> None:
    """AUTO labels to the column on their structure's side; where that column is full, the ones nearest
    the middle go to the other column while it has room (nearest the middle: their leaders pass beside
    the other side's, not across them)."""
    auto = [lab for lab in labels if lab.side not in ("LEFT", "RIGHT")]
    for lab in auto:
        lab.side = "LEFT" if lab.anchor[0] < mid else "RIGHT"
    for side, other, inward in (("LEFT", "RIGHT", -1.0), ("RIGHT", "LEFT", 1.0)):
        count = {s: sum(lab.side == s for lab in labels) for s in (side, other)}
        movable = sorted((lab for lab in auto if lab.side == side), key=lambda lab: inward * lab.anchor[0])
        for lab in movable[: max(0, min(count[side] - capacity, capacity - count[other]))]:
            lab.side = other


def place(labels: list, subject: np.ndarray, font_px: float) -> Layout:
    """The layout of ``labels`` beside the subject (boolean mask of the image: what is drawn)."""
    h, w = subject.shape
    lay = Layout((w, h), font_px)
    if not labels or not subject.any():
        return lay
    cols = np.nonzero(subject.any(axis=0))[0]
    x0, x1 = float(cols[0]), float(cols[-1] + 1)
    mid = 0.5 * (x0 + x1)
    lh, gap = LINE_SPACING * font_px, GAP_PX * font_px
    fnt = font(font_px)
    capacity = max(1, int(h // lh))
    _sides(labels, mid, capacity)
    for side, port_x in (("LEFT", x0 - gap), ("RIGHT", x1 + gap)):
        col = sorted((lab for lab in labels if lab.side == side), key=lambda lab: -lab.area)
        lay.dropped += [lab.name for lab in col[capacity:]]
        col = sorted(col[:capacity], key=lambda lab: lab.anchor[1])
        for lab, y in zip(col, _slots([lab.anchor[1] for lab in col], lh, h)):
            lab.port = (port_x, y)
            lab.width = float(fnt.getlength(lab.text))
        _uncross(col)
        lay.labels += col
    pad = 0.3 * font_px + 0.5 * font_px
    left = [lab.width for lab in lay.labels if lab.side == "LEFT"]
    right = [lab.width for lab in lay.labels if lab.side == "RIGHT"]
    lay.left = int(np.ceil(max(0.0, max(left) + pad - (x0 - gap)))) if left else 0
    lay.right = int(np.ceil(max(0.0, x1 + gap + pad + max(right) - w))) if right else 0
    return lay


def draw_png(path: str, lay: Layout) -> None:
    """The labels drawn onto the PNG at ``path`` (its canvas widened by the layout's margins; an opaque
    background continues into them). Its DPI is kept; the config note is added afterwards."""
    with Image.open(path) as im:
        dpi = im.info.get("dpi")
        img = im.convert("RGBA")
    w, h = img.size
    opaque = img.getextrema()[3][0] == 255
    canvas = Image.new("RGBA", (lay.left + w + lay.right, h), img.getpixel((0, 0)) if opaque else (0, 0, 0, 0))
    canvas.paste(img, (lay.left, 0))
    d = ImageDraw.Draw(canvas)
    fnt = font(lay.font_px)
    line_w = max(1, round(lay.font_px / 12))
    dot = max(1.5, lay.font_px / 7)

    def at(p):
        return (p[0] + lay.left, p[1])

    for lab in lay.labels:
        d.line([at(lab.anchor), at(lab.port)], fill=HALO, width=line_w + 2)
        d.line([at(lab.anchor), at(lab.port)], fill=INK, width=line_w)
        ax, ay = at(lab.anchor)
        d.ellipse([ax - dot, ay - dot, ax + dot, ay + dot], fill=INK, outline=HALO)
        x0, _, x1, _ = lab.box(lay.font_px)
        d.text(
            at(((x0, lab.port[1]))),
            lab.text,
            fill=INK,
            font=fnt,
            anchor="lm",
            stroke_width=max(1, line_w),
            stroke_fill=HALO,
        )
    with replaced_atomically(path, ".png") as tmp:
        canvas.save(tmp, format="PNG", **({"dpi": dpi} if dpi else {}))


def placed_points(scene, size: tuple) -> list:
    """[(name, (x, y))]: the scene's empties named ``label: NAME``, projected into the camera's image of
    ``size`` pixels (those in front of the camera and inside the frame)."""
    # bpy_extras exists only inside Blender: imported here, so the layout above runs without it
    from bpy_extras.object_utils import world_to_camera_view

    w, h = size
    out = []
    for ob in scene.objects:
        if ob.type != "EMPTY" or not ob.name.lower().startswith("label:"):
            continue
        u, v, z = world_to_camera_view(scene, scene.camera, ob.matrix_world.translation)
        if z > 0 and 0 <= u <= 1 and 0 <= v <= 1:
            out.append((ob.name.split(":", 1)[1].strip(), (u * w, (1 - v) * h)))
    return out


def layout(scene, settings, dpi: float, masks: list, scale: float, png: str) -> Layout:
    """The labels of the image at ``png`` (as rendered, before any label): the structures of ``masks``
    (at ``scale`` of its size) and the scene's placed empties over the subject (the PNG's drawn
    pixels), laid out at ``settings.font_size`` points at ``dpi``."""
    with Image.open(png) as im:
        subject = np.asarray(im.convert("RGBA"))[..., 3] > 12
    h, w = subject.shape
    points = [(n, p) for n, p in placed_points(scene, (w, h)) if subject[min(h - 1, int(p[1])), min(w - 1, int(p[0]))]]
    labels = candidates(masks, points, scale, settings)
    return place(labels, subject, settings.font_size * dpi / 72.0)
