# SPDX-License-Identifier: GPL-3.0-or-later
"""A look's levels: ``LevelStyle``, one level's complete style stack (its own settings, then each level
part's and style's settings, generated from the style registry), the default levels and their order."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

from ..siblings import schema, styles
from .transfer import AT_DOC

Settings, num, choice, flag, text, nested, colour = (
    schema.Settings,
    schema.num,
    schema.choice,
    schema.flag,
    schema.text,
    schema.nested,
    schema.colour,
)

SHADING_STYLES = styles.SHADING_STYLES
MAX_LEVELS = 8


def _which_densities() -> list:
    """The level's name and which densities it holds: its threshold, shading, filtered grids."""
    return [
        ("name", str, text("bone", "Name of the level (shown on its tab)", required=True)),
        (
            "min_density",
            float,
            num(
                0.46,
                0.0,
                1.0,
                "Densities from here up to the next denser level's threshold belong to this level",
                label="Threshold",
            ),
        ),
        (
            "shading",
            str,
            choice(
                "PHONG",
                SHADING_STYLES,
                "Stylised shading of this level",
                docs={k: s.doc for k, s in styles.STYLES.items()},
            ),
        ),
        ("filtered", bool, flag(False, "Use the import's 3D-filtered density and normals in this level")),
        (
            "at",
            str,
            text("", "Start the level, " + AT_DOC + " (the last level always starts at 0)", label="Threshold at"),
        ),
    ]


def _which_labels_and_depths() -> list:
    """A label level's labels and densities, and the depth below the body's surface a level starts at."""
    return [
        (
            "labels",
            str,
            text(
                "",
                "A label level: the segmentation labels it shows, by name, id or pattern, | "
                "separated (liver | vertebrae_* | 5; 'unlabelled': tissue without a label; '-name' "
                "leaves one out); the threshold then does not apply. Empty: a density level",
                label="Labels",
            ),
        ),
        (
            "density_from",
            float,
            num(
                0.0,
                0.0,
                1.0,
                "A label level holds only its labels' densities from this "
                "(e.g. 0.46: the bone of the vertebrae, not their marrow); 0: all of them",
                label="Densities from",
            ),
        ),
        (
            "min_depth",
            float,
            num(
                0.0,
                0.0,
                300.0,
                "Only tissue at least this deep below the body's surface, in mm, "
                "belongs to this level; shallower tissue falls to the levels after it (e.g. the "
                "brain without the scalp, whose fat is as bright in T1). 0: any depth",
                label="Min depth (mm)",
                soft=(0.0, 60.0),
            ),
        ),
    ]


def _own_colour() -> list:
    """The level's own colour and opacity, instead of the transfer function's or scaling it."""
    return [
        (
            "own_colour",
            bool,
            flag(
                False, "Colour and opacity from the level (below) instead of the transfer function", label="Own colour"
            ),
        ),
        (
            "label_colour",
            bool,
            flag(
                False,
                "A label level: its own colour from the segmentation (a 3D Slicer "
                ".seg.nrrd's colour of its first label that has one), placed on each scan",
                label="Colour from segmentation",
            ),
        ),
        ("colour", tuple, colour((0.85, 0.32, 0.25), "The level's own colour (with Own colour)")),
        (
            "opacity",
            float,
            num(0.6, 0.0, 1.0, "The level's own opacity, on the transfer function's scale (with Own colour)"),
        ),
        (
            "opacity_scale",
            float,
            num(
                1.0,
                0.0,
                1.0,
                "This level's opacity (the transfer function's, or its own) "
                "times this: e.g. a faint context of the same densities as the focus",
                label="Opacity scale",
            ),
        ),
    ]


def _style_tables() -> list:
    """(attribute, settings class) of each level part and style, in panel order: edges, stylised shading,
    abstraction."""
    edges = [p for p in styles.PARTS if p.box == "Edges"]
    rest = [p for p in styles.PARTS if p.box != "Edges"]
    return (
        [(p.attr, p.params) for p in edges]
        + [(s.attr, s.params) for s in styles.STYLES.values() if s.attr and s.params]
        + [(p.attr, p.params) for p in rest]
    )


def _level_fields() -> list:
    """The LevelStyle fields: its own, then each level part and style's settings, in panel order."""
    own = _which_densities() + _which_labels_and_depths() + _own_colour()
    return own + [(attr, cls, nested(cls, doc=f"{cls.__name__} settings")) for attr, cls in _style_tables()]


if TYPE_CHECKING:  # for type checkers: the fields are made at import time from the style and effect registries

    class LevelStyle(Settings):
        style: Any
        style_settings: Any

        def __init__(self, **fields: Any) -> None: ...
        def __getattr__(self, name: str) -> Any: ...
        def __setattr__(self, name: str, value: Any) -> None: ...
else:
    LevelStyle = dataclasses.make_dataclass(
        "LevelStyle",
        _level_fields(),
        bases=(Settings,),
        namespace={
            "__doc__": "The complete style stack of one level: edges + one stylised shading + abstraction.",
            "__module__": __name__,
            "style": property(lambda self: styles.STYLES[self.shading]),
            "style_settings": property(lambda self: getattr(self, self.style.attr) if self.style.attr else None),
        },
    )


def default_levels() -> list:
    """Focus + context: bone with Phong and contours; skin desaturated, unshaded, no contours."""
    parts = styles.PARAMETERS
    # bone surfaces are clean: no gradient gate needed (and the gradient grid is then not read)
    bone = LevelStyle(name="bone", min_density=0.46, shading="PHONG", contours=parts["contours"](gradient_gate=0.0))
    skin = LevelStyle(
        name="skin",
        min_density=0.0,
        shading="NONE",
        contours=parts["contours"](enabled=False),
        abstraction=parts["abstraction"](saturation=True, saturation_factor=1.6),
    )
    return [bone, skin]


def densest_first(level: dict):
    """Merged levels in their order: label levels first (in their order), then density levels densest
    first; a bad value sorts last and is reported later."""
    if level.get("labels"):
        return (0, 0.0)
    d = level.get("min_density")
    return (1, -d if isinstance(d, (int, float)) and not isinstance(d, bool) else 1.0)
