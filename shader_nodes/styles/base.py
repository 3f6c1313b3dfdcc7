# SPDX-License-Identifier: GPL-3.0-or-later
"""What a shading style and a level part are, for the registry (plain Python, no Blender).

A **style** (one per module of this package) is: its parameter settings class (defaults declared
once, in the schema), the node-group inputs derived from those fields, the node builder that turns
the shared per-sample quantities into a colour, and what the panel draws for it.

A **level part** (contours, saturation variation, depth cueing) is the same, applied around the
style in every level's group: ``build`` takes the colour so far and returns the new one. An opacity
part (boundary and silhouette enhancement; the contours' ink) scales the level's opacity, outside the
group.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from ..schema import Texture, draw_settings, kinds

# Per-sample quantities every level group receives (name, socket type, default).
COMMON_INPUTS = [
    ("Color", "NodeSocketColor", (1.0, 1.0, 1.0)),
    ("NdotL", "NodeSocketFloat", 0.0),
    ("NdotV", "NodeSocketFloat", 1.0),
    ("RdotV", "NodeSocketFloat", 0.0),
    ("Gradient", "NodeSocketFloat", 0.0),
    ("Pixel", "NodeSocketVector", (0.0, 0.0, 0.0)),
    ("Depth", "NodeSocketFloat", 0.5),
    # 0 at the near side of the scan's bounding sphere, 1 at its far side, linear in distance
    ("Far", "NodeSocketFloat", 0.5),
    # the world normal n (facing any way), and where the sample's density lies in the level's densities
    # (0 at its threshold, 1 at the top of its range: ``filtered.level_range``)
    ("Normal", "NodeSocketVector", (0.0, 0.0, 1.0)),
    ("Level Position", "NodeSocketFloat", 0.0),
    # with width-controlled contours (``contours``): the curvature form along the view direction and
    # the width of a pixel at the sample, each scaled so that their product needs no division
    # (``contours.view_curvature``, ``contours.pixel_size``)
    ("View Curvature", "NodeSocketFloat", 0.0),
    ("Pixel Size", "NodeSocketFloat", 0.0),
]


def derived_sockets(params: type | None, prefix: str = "") -> list:
    """Node-group inputs of a settings class: one per field (or slot) that has a socket."""
    if params is None:
        return []
    defaults = params()
    out = []
    for name, kind in kinds(params):
        out += kind.sockets(name, getattr(defaults, name), prefix)
    return out


def derived_values(settings: Any, prefix: str = "") -> dict:
    """Socket name -> value for the inputs of :func:`derived_sockets`."""
    if settings is None:
        return {}
    out = {}
    for name, kind in kinds(type(settings)):
        out.update(kind.socket_values(name, getattr(settings, name), prefix))
    return out


@dataclasses.dataclass(frozen=True)
class Style:
    """One stylised shading. ``attr``: the LevelStyle field that holds its parameters."""

    key: str
    build: Callable  # (TreeBuilder, group input node, settings) -> colour socket
    params: type | None = None
    attr: str | None = None
    note: str = ""  # the panel's line for a style without parameters
    doc: str = ""
    needs: frozenset = frozenset()  # scene needs, e.g. {"pixel_exact"} (EEVEE 1-2 px froxels)
    samples: float = 1.0  # Cycles samples it needs, times a quality's (bench/bench_quality.py)
    # EEVEE render samples it needs beyond ``samples``, times a quality's (bench/bench_eevee.py): the froxels'
    # jitter between them resolves what is finer than a slice; the frame's froxels, a GPU's cost, stay the same
    eevee_samples: float = 1.0
    images: Callable | None = None  # settings -> {node name: image reference} (textures)
    image_what: str = "texture"  # what its images are, in messages
    structure: Callable | None = None  # settings -> str: what its nodes depend on besides the style
    panel: Callable | None = None  # (layout, pg) -> None: its panel rows (default: every field)

    def sockets(self) -> list:
        return derived_sockets(self.params)

    def values(self, settings: Any) -> dict:
        return derived_values(settings)

    @property
    def square_images(self) -> bool:
        """Its images must be square (lit spheres): an image field of its settings says so."""
        return any(isinstance(k, Texture) and k.square for _n, k in kinds(self.params)) if self.params else False

    def structure_key(self, settings: Any) -> str:
        return self.structure(settings) if self.structure else ""

    def draw(self, layout: Any, pg: Any) -> None:
        if self.panel is not None:
            self.panel(layout, pg)
        elif self.params is None:
            layout.label(text=self.note)
        else:
            draw_settings(layout, pg, self.params)


@dataclasses.dataclass(frozen=True)
class LevelPart:
    """One optional stage of every level's stack (its inputs exist in every group; its nodes only
    while ``active(settings)``). ``box``: the panel box it is drawn in."""

    attr: str
    params: type
    build: Callable | None  # (TreeBuilder, group input node, colour, settings) -> colour
    active: Callable  # settings -> bool
    structure: Callable  # settings -> str (what the group's nodes depend on)
    box: str
    values: Callable | None = None  # settings -> socket values (default: derived from the fields)
    draw: Callable | None = None  # (layout, pg) -> None
    prefix: str = ""
    # A part that scales the level's opacity (``level_opacity``, outside the group): (TreeBuilder,
    # {socket: value node}, shared quantities, settings) -> factor socket. One without ``build`` has no
    # nodes or inputs in the level's group; one with both (contours: colour and ink) says with
    # ``opacity_active`` when its opacity nodes are there (default: ``active``).
    opacity: Callable | None = None
    opacity_active: Callable | None = None

    def acts_on_opacity(self, settings: Any) -> bool:
        return self.opacity is not None and (self.opacity_active or self.active)(settings)

    def sockets(self) -> list:
        return derived_sockets(self.params, self.prefix)

    def socket_values(self, settings: Any) -> dict:
        return self.values(settings) if self.values else derived_values(settings, self.prefix)
