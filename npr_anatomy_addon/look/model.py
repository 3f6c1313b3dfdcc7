# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed description of a look: transfer function, levels and their style stacks, lighting,
render settings, image-space stack.

Plain dataclasses, no Blender (a level's style stack: ``look.levels``; a look placed on a scan:
``look.placement``): the importer, the material builders, the scripts and the tests all
speak these types, and every one of them round-trips through ``to_dict`` / ``from_dict`` (the form
config files use). Fields are declared once, in the schema (``shader_nodes.schema``); the style
stack of a level is generated from the style registry (``shader_nodes.styles``), so a new style
needs no change here. Unknown keys and bad values raise :class:`LookError` naming the key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..siblings import effects, schema
from .levels import MAX_LEVELS, LevelStyle, default_levels, densest_first
from .transfer import TransferFunction

LookError = schema.LookError
Settings, num, choice, flag, text, vector, nested, items = (
    schema.Settings,
    schema.num,
    schema.choice,
    schema.flag,
    schema.text,
    schema.vector,
    schema.nested,
    schema.items,
)

LIGHT_MODES = ("HEADLIGHT", "OBJECT")


@dataclass
class Lighting(Settings):
    """HEADLIGHT: a light that follows the camera, from a direction offset up/left of the view axis
    (``headlight_offset`` = (right, up) in units of the view distance; (0, 0) = exactly from the camera).
    OBJECT: from the light object named ``light`` (sun: along its axis; others: from its position)."""

    mode: str = choice(
        "HEADLIGHT",
        LIGHT_MODES,
        "Light that follows the camera, or a light object of the scene",
        docs={"HEADLIGHT": "A light that follows the camera", "OBJECT": "The light object named below"},
    )
    light: str = text("", "Name of the light object that lights the scan")
    headlight_offset: tuple = vector(
        lambda: (-0.35, 0.45),
        2,
        -5.0,
        5.0,
        "Light direction offset from the view axis (right, up), in view distances",
        min_len=2,
        as_tuple=True,
    )

    def rules(self) -> None:
        if self.mode == "OBJECT" and not self.light:
            raise LookError("light: mode OBJECT needs the name of a light object")


ENGINES = ("CYCLES", "EEVEE")
QUALITIES = ("PREVIEW", "DRAFT", "FINAL")


@dataclass
class RenderSettings(Settings):
    engine: str = choice("CYCLES", ENGINES, "Render engine: Cycles (exact) or EEVEE (fast, froxel volumes)")
    quality: str = choice(
        "FINAL",
        QUALITIES,
        "Render quality, set by measured image quality: PREVIEW (>= 30 dB, "
        "a quick look; Cycles renders 42% of the pixels and resamples), "
        "DRAFT (>= 36 dB), FINAL (>= 42 dB, clean)",
        numbers={"DRAFT": 0, "FINAL": 1, "PREVIEW": 2},
    )  # .blend files from before PREVIEW
    sample_factor: float = num(
        1.0,
        1.0,
        16.0,
        "Times the quality's Cycles samples, for looks whose surfaces "
        "need more to be clean (a hatching level already doubles them)",
    )
    denoise: bool = flag(
        True,
        "Denoise Cycles renders as the quality says (OpenImageDenoise on the colour and the "
        "alpha); off: every pixel as sampled, nothing spread to its neighbours",
    )
    max_step: float = num(
        2.0,
        1.0,
        2.0,
        "The coarsest ray-marching step (x voxel size) any quality may use, for "
        "looks whose thin surfaces need fine steps (1: every quality's finest)",
    )
    final_step: float = num(
        1.0,
        0.25,
        1.0,
        "FINAL's ray-marching step (x voxel size), for looks whose thin surfaces or soft label edges "
        "one-voxel steps draw biased (0.5: converged in depth, at twice FINAL's render time)",
    )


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


if TYPE_CHECKING:  # as LevelStyle

    class PostStack(_PostStack):
        def __init__(self, **fields: Any) -> None: ...
        def __getattr__(self, name: str) -> Any: ...
else:
    PostStack = dataclasses.make_dataclass(
        "PostStack",
        _post_fields(),
        bases=(_PostStack,),
        namespace={"__module__": __name__, "__doc__": _PostStack.__doc__},
    )


LOOK_MODALITIES = ("ANY", "CT", "CTA", "MRI", "MRI_T1", "MRI_T2", "OTHER")


CUT_DIRECTIONS = ("LEFT", "RIGHT", "POSTERIOR", "ANTERIOR", "SUPERIOR", "INFERIOR")


@dataclass
class Cutaway(Settings):
    """Cut the volume open with an empty you move (keyframeable): a plane or a box, cutting the context
    levels (the focus stays whole) or every level."""

    enabled: bool = flag(False, "Cut the volume open with the cutter empty")
    cutter: str = text(
        "",
        "The empty that cuts (Add Cutter makes one at the scan's centre); moving, rotating, "
        "scaling or keyframing it moves the cut",
    )
    shape: str = choice(
        "PLANE",
        ("PLANE", "BOX"),
        "PLANE: cut away the side the empty's +Z axis points to; BOX: "
        "cut away the inside of the empty's cube (display size x scale)",
        docs={"PLANE": "The half space the empty's +Z points into", "BOX": "The inside of the empty's cube"},
    )
    cuts: str = choice(
        "CONTEXT",
        ("CONTEXT", "ALL"),
        "CONTEXT: cut the levels after the first, the focus stays whole (a cutaway); ALL: cut every level (a section)",
        docs={"CONTEXT": "The context levels: the focus stays whole", "ALL": "Every level: a section through all"},
    )
    # Without a cutter object (a look file, the command line), the cutaway makes one, parented to the scan:
    position: tuple = vector(
        lambda: (0.0, 0.0, 0.0),
        3,
        -1e4,
        1e4,
        "Without a cutter: where it sits, in mm from "
        "the middle of the scan's tissue, along the patient's left, posterior and superior",
        min_len=3,
        as_tuple=True,
    )
    direction: str = choice(
        "LEFT", CUT_DIRECTIONS, "Without a cutter: the patient direction its +Z points to (a plane cuts away that side)"
    )
    size: float = num(50.0, 0.1, 1e4, "Without a cutter: half the box's side, in mm", soft=(5.0, 200.0))


@dataclass
class LabelSettings(Settings):
    """What the segmentation's labels do besides the label levels: hidden labels and ghosting."""

    hidden: str = text("", "Labels not drawn at all (names, ids or patterns, | separated): their voxels are clear")
    ghosting: float = num(
        0.0,
        0.0,
        1.0,
        "Fade the context levels near the focus (a label level first), so the focus "
        "shows through its surroundings: 0 off, 1 clear at the focus",
    )
    ghost_radius: float = num(
        15.0,
        1.0,
        200.0,
        "How far from the focus the context is faded fully, in mm (it fades back in over half as far again)",
        soft=(3.0, 60.0),
    )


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
    levels: list = items(
        LevelStyle,
        default_levels,
        1,
        MAX_LEVELS,
        "Levels, focus first (densest first)",
        key="name",
        order=densest_first,
    )
    level_blend: float = num(0.02, 0.0, 0.2, "Width of the smooth transition between levels, in density")
    lighting: Lighting = nested(Lighting, doc="Where the light comes from")
    render: RenderSettings = nested(RenderSettings, section="render", doc="Engine and quality")
    post: PostStack = nested(PostStack, section="post", doc="The image-space (compositor) stack")
    cutaway: Cutaway = nested(Cutaway, doc="Cut the volume open with an empty")
    labels: LabelSettings = nested(LabelSettings, doc="Hidden labels and ghosting (scans with a label map)")
    modality: str = choice(
        "ANY",
        LOOK_MODALITIES,
        "The kind of scan this look is made for: applying it to another "
        "kind is refused (ANY: every scan; MRI: T1 or T2)",
        docs={"ANY": "Every kind of scan", "MRI": "MRI of any weighting"},
    )
    brain_mask: bool = flag(
        False,
        "The look shows a whole-head MRI's brain: importing a scan with it finds the "
        "brain (the label 'brain'); where none is found, its brain level falls back to depth "
        "below the scalp",
        label="Brain mask",
    )

    def rules(self) -> None:
        names = [lv.name for lv in self.levels]
        if len(set(names)) != len(names):
            raise LookError(f"levels: names must differ (a config changes a level by its name), got {names}")
        if self.levels[-1].labels:
            raise LookError(
                f"levels[{self.levels[-1].name}].labels: the last level holds what no other level takes: "
                "a density level (add one after it, e.g. the unlabelled tissue or the skin)"
            )
        if self.levels[-1].min_depth > 0:
            raise LookError(
                f"levels[{self.levels[-1].name}].min_depth: the last level holds what no other level "
                "takes, at any depth: give the minimum depth to a level before it"
            )
        mins = [lv.min_density for lv in self.levels if not lv.labels]
        if mins != sorted(mins, reverse=True) or len(set(mins)) != len(mins):
            raise LookError(f"levels: min_density must strictly decrease from the first density level, got {mins}")
        if mins[-1] != 0.0:
            raise LookError(
                f"levels[{len(self.levels) - 1}].min_density: the last level must start at 0 (it holds "
                f"every density below the levels before it), got {mins[-1]}: densities below it would "
                "belong to no level"
            )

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

    def eevee_sample_factor(self) -> float:
        """How many times a quality's EEVEE render samples the look needs: :meth:`sample_factor`, times
        what its styles need beyond it on froxels (X-Toon's depth steps with the slices)."""
        return self.sample_factor() * max([1.0] + [lv.style.eevee_samples for lv in self.levels])
