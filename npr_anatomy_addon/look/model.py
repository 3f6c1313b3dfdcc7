# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed description of a look: transfer function, levels and their style stacks, lighting,
render settings, image-space stack.

Plain dataclasses, no Blender: the importer, the material builders, the scripts and the tests all
speak these types, and every one of them round-trips through ``to_dict`` / ``from_dict`` (the form
config files use). Fields are declared once, in the schema (``shader_nodes.schema``); the style
stack of a level is generated from the style registry (``shader_nodes.styles``), so a new style
needs no change here. Unknown keys and bad values raise :class:`LookError` naming the key.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..io import tissue_classes
from ..io.label_maps import select
from ..io.scan_info import ScanInfo
from ..siblings import effects, schema, styles
from .brain_focus import fallback
from .transfer import AT_DOC, PEAKS, TransferFunction, placed_points, shift_and_stretch

LookError = schema.LookError
Settings, num, choice, flag, text, vector, nested, items, colour = (
    schema.Settings, schema.num, schema.choice, schema.flag, schema.text, schema.vector, schema.nested, schema.items,
    schema.colour)

SHADING_STYLES = styles.SHADING_STYLES
MAX_LEVELS = 8


def _level_fields() -> list:
    """The LevelStyle fields: its own, then each level part and style's settings, in panel order
    (edges, stylised shading, abstraction)."""
    edges = [p for p in styles.PARTS if p.box == "Edges"]
    rest = [p for p in styles.PARTS if p.box != "Edges"]
    tables = [(p.attr, p.params) for p in edges] \
        + [(s.attr, s.params) for s in styles.STYLES.values() if s.attr and s.params] \
        + [(p.attr, p.params) for p in rest]
    own = [
        ("name", str, text("bone", "Name of the level (shown on its tab)", required=True)),
        ("min_density", float, num(0.46, 0.0, 1.0, "Densities from here up to the next denser level's "
                                   "threshold belong to this level", label="Threshold")),
        ("shading", str, choice("PHONG", SHADING_STYLES, "Stylised shading of this level",
                                docs={k: s.doc for k, s in styles.STYLES.items()})),
        ("filtered", bool, flag(False, "Use the import's 3D-filtered density and normals in this level")),
        ("at", str, text("", "Start the level, " + AT_DOC + " (the last level always starts at 0)",
                         label="Threshold at")),
        ("labels", str, text("", "A label level: the segmentation labels it shows, by name, id or pattern, | "
                             "separated (liver | vertebrae_* | 5; 'unlabelled': tissue without a label; '-name' "
                             "leaves one out); the threshold then does not apply. Empty: a density level",
                             label="Labels")),
        ("density_from", float, num(0.0, 0.0, 1.0, "A label level holds only its labels' densities from this "
                                    "(e.g. 0.46: the bone of the vertebrae, not their marrow); 0: all of them",
                                    label="Densities from")),
        ("min_depth", float, num(0.0, 0.0, 300.0, "Only tissue at least this deep below the body's surface, in mm, "
                                 "belongs to this level; shallower tissue falls to the levels after it (e.g. the "
                                 "brain without the scalp, whose fat is as bright in T1). 0: any depth",
                                 label="Min depth (mm)", soft=(0.0, 60.0))),
        ("own_colour", bool, flag(False, "Colour and opacity from the level (below) instead of the transfer "
                                  "function", label="Own colour")),
        ("label_colour", bool, flag(False, "A label level: its own colour from the segmentation (a 3D Slicer "
                                    ".seg.nrrd's colour of its first label that has one), placed on each scan",
                                    label="Colour from segmentation")),
        ("colour", tuple, colour((0.85, 0.32, 0.25), "The level's own colour (with Own colour)")),
        ("opacity", float, num(0.6, 0.0, 1.0, "The level's own opacity, on the transfer function's scale (with Own "
                               "colour)")),
        ("opacity_scale", float, num(1.0, 0.0, 1.0, "This level's opacity (the transfer function's, or its own) "
                                     "times this: e.g. a faint context of the same densities as the focus",
                                     label="Opacity scale")),
    ]
    return own + [(attr, cls, nested(cls, doc=f"{cls.__name__} settings")) for attr, cls in tables]


if TYPE_CHECKING:   # for type checkers: the fields are made at import time from the style and effect registries
    class LevelStyle(Settings):
        style: Any
        style_settings: Any

        def __init__(self, **fields: Any) -> None: ...
        def __getattr__(self, name: str) -> Any: ...
        def __setattr__(self, name: str, value: Any) -> None: ...
else:
    LevelStyle = dataclasses.make_dataclass("LevelStyle", _level_fields(), bases=(Settings,), namespace={
        "__doc__": "The complete style stack of one level: edges + one stylised shading + abstraction.",
        "__module__": __name__,
        "style": property(lambda self: styles.STYLES[self.shading]),
        "style_settings": property(lambda self: getattr(self, self.style.attr) if self.style.attr else None),
    })


LIGHT_MODES = ("HEADLIGHT", "OBJECT")


@dataclass
class Lighting(Settings):
    """HEADLIGHT: a light that follows the camera, from a direction offset up/left of the view axis
    (``headlight_offset`` = (right, up) in units of the view distance; (0, 0) = exactly from the camera).
    OBJECT: from the light object named ``light`` (sun: along its axis; others: from its position)."""

    mode: str = choice("HEADLIGHT", LIGHT_MODES, "Light that follows the camera, or a light object of the scene",
                       docs={"HEADLIGHT": "A light that follows the camera",
                             "OBJECT": "The light object named below"})
    light: str = text("", "Name of the light object that lights the scan")
    headlight_offset: tuple = vector(lambda: (-0.35, 0.45), 2, -5.0, 5.0,
                                     "Light direction offset from the view axis (right, up), in view distances",
                                     min_len=2, as_tuple=True)

    def rules(self) -> None:
        if self.mode == "OBJECT" and not self.light:
            raise LookError("light: mode OBJECT needs the name of a light object")


ENGINES = ("CYCLES", "EEVEE")
QUALITIES = ("PREVIEW", "DRAFT", "FINAL")


@dataclass
class RenderSettings(Settings):
    engine: str = choice("CYCLES", ENGINES, "Render engine: Cycles (exact) or EEVEE (fast, froxel volumes)")
    quality: str = choice("FINAL", QUALITIES, "Render quality, set by measured image quality: PREVIEW (>= 30 dB, "
                                              "a quick look; Cycles renders 42% of the pixels and resamples), "
                                              "DRAFT (>= 36 dB), FINAL (>= 42 dB, clean)",
                          numbers={"DRAFT": 0, "FINAL": 1, "PREVIEW": 2})   # .blend files from before PREVIEW
    sample_factor: float = num(1.0, 1.0, 16.0, "Times the quality's Cycles samples, for looks whose surfaces "
                                               "need more to be clean (a hatching level already doubles them)")
    denoise: bool = flag(True, "Denoise Cycles renders as the quality says (OpenImageDenoise on the colour and the "
                               "alpha); off: every pixel as sampled, nothing spread to its neighbours")
    max_step: float = num(2.0, 1.0, 2.0, "The coarsest ray-marching step (x voxel size) any quality may use, for "
                                         "looks whose thin surfaces need fine steps (1: every quality's finest)")


def _post_fields() -> list:
    return [(e.attr, e.params, nested(e.params, doc=e.title)) for e in effects.EFFECTS]


class _PostStack(Settings):
    """The optional image-space stage (off unless a method is chosen): abstraction, then edges."""

    @property
    def enabled(self) -> bool:
        return any(e.enabled(getattr(self, e.attr)) for e in effects.EFFECTS)

    def active(self) -> list:
        """(effect, settings) of the effects that are on, in stack order."""
        return [(e, getattr(self, e.attr)) for e in effects.EFFECTS if e.enabled(getattr(self, e.attr))]

    def aux_modes(self) -> set:
        """The auxiliary images the stack needs: "FOCUS_MASK", "DEPTH", "NORMAL"."""
        need = set()
        for effect, settings in self.active():
            need |= effect.aux_modes(settings)
        return need


if TYPE_CHECKING:   # as LevelStyle
    class PostStack(_PostStack):
        def __init__(self, **fields: Any) -> None: ...
        def __getattr__(self, name: str) -> Any: ...
else:
    PostStack = dataclasses.make_dataclass("PostStack", _post_fields(), bases=(_PostStack,),
                                           namespace={"__module__": __name__, "__doc__": _PostStack.__doc__})


def default_levels() -> list:
    """Focus + context: bone with Phong and contours; skin desaturated, unshaded, no contours."""
    parts = styles.PARAMETERS
    # bone surfaces are clean: no gradient gate needed (and the gradient grid is then not read)
    bone = LevelStyle(name="bone", min_density=0.46, shading="PHONG", contours=parts["contours"](gradient_gate=0.0))
    skin = LevelStyle(name="skin", min_density=0.0, shading="NONE", contours=parts["contours"](enabled=False),
                      abstraction=parts["abstraction"](saturation=True, saturation_factor=1.6))
    return [bone, skin]


def _densest_first(level: dict):
    """Merged levels in their order: label levels first (in their order), then density levels densest
    first; a bad value sorts last and is reported later."""
    if level.get("labels"):
        return (0, 0.0)
    d = level.get("min_density")
    return (1, -d if isinstance(d, (int, float)) and not isinstance(d, bool) else 1.0)


LOOK_MODALITIES = ("ANY", "CT", "CTA", "MRI", "MRI_T1", "MRI_T2", "OTHER")


MRI_LOOKS = ("MRI", "MRI_T1", "MRI_T2")


def kind_unknown(meta: dict) -> bool:
    """Whether the scan of ``meta`` is OTHER because nothing said what it is (a NIfTI or MetaImage has no
    modality tag, and the import's modality was AUTO), not because the user said so."""
    return meta.get("modality", "OTHER") == "OTHER" and (meta.get("settings") or {}).get("modality", "AUTO") == "AUTO"


def modality_note(look: Look, meta: dict, scan: str = "") -> str:
    """One line when a look made for MRI is applied to a scan whose kind is not known (it applies: such files
    are mostly MRI, and refusing them would make MRI looks useless on NIfTI files); "" otherwise."""
    if look.modality in MRI_LOOKS and kind_unknown(meta):
        return (f"{scan or meta.get('name', 'the scan')}: the look is made for {look.modality} scans and this "
                "scan's kind is not known (no modality tag): applied as one; if it is not, set the modality when "
                "importing it")
    return ""


def fits(look_modality: str, scan_modality: str) -> bool:
    """Whether a look for ``look_modality`` applies to a scan of ``scan_modality`` (a scan of unknown kind:
    ``placed`` also applies MRI looks, with ``modality_note``)."""
    if look_modality in ("ANY", scan_modality):
        return True
    return (look_modality == "MRI" and scan_modality.startswith("MRI")) or (look_modality == "CT"
                                                                            and scan_modality == "CTA")


CUT_DIRECTIONS = ("LEFT", "RIGHT", "POSTERIOR", "ANTERIOR", "SUPERIOR", "INFERIOR")


@dataclass
class Cutaway(Settings):
    """Cut the volume open with an empty you move (keyframeable): a plane or a box, cutting the context
    levels (the focus stays whole) or every level."""

    enabled: bool = flag(False, "Cut the volume open with the cutter empty")
    cutter: str = text("", "The empty that cuts (Add Cutter makes one at the scan's centre); moving, rotating, "
                       "scaling or keyframing it moves the cut")
    shape: str = choice("PLANE", ("PLANE", "BOX"), "PLANE: cut away the side the empty's +Z axis points to; BOX: "
                        "cut away the inside of the empty's cube (display size x scale)",
                        docs={"PLANE": "The half space the empty's +Z points into",
                              "BOX": "The inside of the empty's cube"})
    cuts: str = choice("CONTEXT", ("CONTEXT", "ALL"), "CONTEXT: cut the levels after the first, the focus stays "
                       "whole (a cutaway); ALL: cut every level (a section)",
                       docs={"CONTEXT": "The context levels: the focus stays whole",
                             "ALL": "Every level: a section through all"})
    # Without a cutter object (a look file, the command line), the cutaway makes one, parented to the scan:
    position: tuple = vector(lambda: (0.0, 0.0, 0.0), 3, -1e4, 1e4, "Without a cutter: where it sits, in mm from "
                             "the middle of the scan's tissue, along the patient's left, posterior and superior",
                             min_len=3, as_tuple=True)
    direction: str = choice("LEFT", CUT_DIRECTIONS, "Without a cutter: the patient direction its +Z points to (a "
                            "plane cuts away that side)")
    size: float = num(50.0, 0.1, 1e4, "Without a cutter: half the box's side, in mm", soft=(5.0, 200.0))


@dataclass
class LabelSettings(Settings):
    """What the segmentation's labels do besides the label levels: hidden labels and ghosting."""

    hidden: str = text("", "Labels not drawn at all (names, ids or patterns, | separated): their voxels are clear")
    ghosting: float = num(0.0, 0.0, 1.0, "Fade the context levels near the focus (a label level first), so the focus "
                          "shows through its surroundings: 0 off, 1 clear at the focus")
    ghost_radius: float = num(15.0, 1.0, 200.0, "How far from the focus the context is faded fully, in mm (it "
                              "fades back in over half as far again)",
                              soft=(3.0, 60.0))


@dataclass
class Look(Settings):
    """One illustration's look: transfer function, levels (focus first) and their styles, lighting, render.

    Levels are ordered from the densest down; level i holds samples with
    ``levels[i].min_density <= density < levels[i-1].min_density`` (smoothed over ``level_blend``),
    and the last level's ``min_density`` is 0. The default threshold 0.46 sits between soft tissue
    (0.38-0.41) and bone (from 0.48) in the import's density scale.

    A label level (``labels``) holds the voxels of its labels (with densities from its ``min_density``);
    it takes them before the levels after it, so label levels usually come first. The density levels
    keep the order above among themselves, and the last level is a density level.
    """

    transfer_function: TransferFunction = nested(TransferFunction, doc="Density -> colour and opacity")
    levels: list = items(LevelStyle, default_levels, 1, MAX_LEVELS, "Levels, focus first (densest first)",
                         key="name", order=_densest_first)
    level_blend: float = num(0.02, 0.0, 0.2, "Width of the smooth transition between levels, in density")
    lighting: Lighting = nested(Lighting, doc="Where the light comes from")
    render: RenderSettings = nested(RenderSettings, section="render", doc="Engine and quality")
    post: PostStack = nested(PostStack, section="post", doc="The image-space (compositor) stack")
    cutaway: Cutaway = nested(Cutaway, doc="Cut the volume open with an empty")
    labels: LabelSettings = nested(LabelSettings, doc="Hidden labels and ghosting (scans with a label map)")
    modality: str = choice("ANY", LOOK_MODALITIES, "The kind of scan this look is made for: applying it to another "
                           "kind is refused (ANY: every scan; MRI: T1 or T2)",
                           docs={"ANY": "Every kind of scan", "MRI": "MRI of any weighting"})
    brain_mask: bool = flag(False, "The look shows a whole-head MRI's brain: importing a scan with it finds the "
                            "brain (the label 'brain'); where none is found, its brain level falls back to depth "
                            "below the scalp", label="Brain mask")

    def rules(self) -> None:
        names = [lv.name for lv in self.levels]
        if len(set(names)) != len(names):
            raise LookError(f"levels: names must differ (a config changes a level by its name), got {names}")
        if self.levels[-1].labels:
            raise LookError(f"levels[{self.levels[-1].name}].labels: the last level holds what no other level takes: "
                            "a density level (add one after it, e.g. the unlabelled tissue or the skin)")
        if self.levels[-1].min_depth > 0:
            raise LookError(f"levels[{self.levels[-1].name}].min_depth: the last level holds what no other level "
                            "takes, at any depth: give the minimum depth to a level before it")
        mins = [lv.min_density for lv in self.levels if not lv.labels]
        if mins != sorted(mins, reverse=True) or len(set(mins)) != len(mins):
            raise LookError(f"levels: min_density must strictly decrease from the first density level, "
                            f"got {mins}")
        if mins[-1] != 0.0:
            raise LookError(f"levels[{len(self.levels) - 1}].min_density: the last level must start at 0 (it holds "
                            f"every density below the levels before it), got {mins[-1]}: densities below it would "
                            "belong to no level")

    def level(self, name: str) -> LevelStyle:
        for lv in self.levels:
            if lv.name == name:
                return lv
        raise KeyError(name)

    def needs(self) -> set:
        """What the look's styles need of the scene (e.g. "pixel_exact")."""
        return set().union(*(lv.style.needs for lv in self.levels))

    def sample_factor(self) -> float:
        """How many times a quality's Cycles samples the look needs: its own factor, or its styles'
        (hatching's strokes need more), whichever is larger."""
        return max([1.0, float(self.render.sample_factor)] + [lv.style.samples for lv in self.levels])


def _segmentation_colour(level: LevelStyle, meta: dict) -> None:
    """A label level's own colour from the segmentation's colour of its first label that has one."""
    info = ScanInfo(meta)
    colours = info.label_colours
    for i in sorted(select(info.label_names, level.labels)):
        if i in colours:
            level.colour, level.own_colour = tuple(float(c) for c in colours[i]), True
            return


def placed(look: Look, meta: dict, scan: str = "") -> Look:
    """``look`` with every peak and level threshold that is placed on a tissue class or value
    (``at``) put there on the scan of ``meta``, then the transfer function's shift and stretch
    applied: a copy (the look itself is unchanged), what the material draws. LookError, naming the
    scan, when the scan lacks what the look asks for."""
    where = scan or meta.get("name", "the scan")
    look = fallback(look, meta)
    scan_modality = meta.get("modality", "OTHER")
    if not fits(look.modality, scan_modality) and not modality_note(look, meta):
        raise LookError(f"{where}: the look is made for {look.modality} scans, this one is {scan_modality} "
                        "(if that is wrong, set the modality when importing it)")
    tf = look.transfer_function
    at = any(p.at for p in tf.peaks()) or any(lv.at for lv in look.levels[:-1]) or any(p.at for p in tf.extra_points)
    coloured = any(lv.labels and lv.label_colour for lv in look.levels)
    if not at and not coloured and tf.shift == 0.0 and tf.stretch == 1.0:
        return look
    # a copy of what placing changes (the transfer function, the levels' thresholds); the levels' style
    # tables are shared with ``look``, untouched (a whole deep copy costs more than the edit it serves)
    out = copy.copy(look)
    out.transfer_function = copy.deepcopy(look.transfer_function)
    out.levels = [copy.copy(lv) for lv in look.levels]
    try:
        for name, peak in zip(PEAKS, out.transfer_function.peaks()):
            if peak.at:
                peak.center = tissue_classes.place(peak.at, meta, centre=True)
        if any(p.at for p in tf.extra_points):
            out.transfer_function.extra_points = placed_points(
                tf.extra_points, lambda spec: tissue_classes.place(spec, meta, centre=True, clip=False))
        for lv in out.levels[:-1]:
            if lv.at and not lv.labels:
                lv.min_density = tissue_classes.place(lv.at, meta, centre=False)
            if lv.labels and lv.label_colour:
                _segmentation_colour(lv, meta)
        shift_and_stretch(out.transfer_function, out.levels)   # after placing: it moves the placed values
        return out.validate() if at else out    # shift and stretch keep every value in its range
    except (tissue_classes.PlacementError, LookError) as exc:
        raise LookError(f"{where}: the look does not fit this scan: {exc}") from None
