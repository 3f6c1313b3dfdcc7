# SPDX-License-Identifier: GPL-3.0-or-later
"""Each level's own colour and opacity; the levels' opacities mixed into the sample's by their weights.

A level's style stack starts from the transfer function's colour, or its own (``own_colour``:
``colour``). A level's opacity is the transfer function's, or its own (``own_colour``: ``opacity``), times
its ``opacity_scale`` (a Value node where it is not 1), times the factors of its opacity parts (boundary
and silhouette enhancement, ``styles.enhance``; the contours' ink, ``styles.contours``). The levels'
opacities are mixed in the same priority chain as their closures (level 0 over the rest), so a sample
of level i takes level i's opacity. A look
whose levels all use the transfer function's opacity unchanged has no chain at all (the transfer
function's alpha is the opacity, as before).

The parts' parameters are Value nodes named ``value_name(i, socket)``: editing them sets values; a part
turned on or off changes ``key`` and rebuilds the material.
"""

from __future__ import annotations

from typing import Any

from .build import TreeBuilder, set_socket
from .styles import PARTS

KEY = "npr_level_opacity"  # the structure the tree was built for (see ``key``)
OPACITY_PARTS = tuple(p for p in PARTS if p.opacity is not None)


def colour_name(i: int) -> str:
    return f"NPR Level Colour {i}"


def colour_input(b: TreeBuilder, level: Any, i: int, tf_colour: Any) -> Any:
    """What a level's style stack starts from: the transfer function's colour or the level's own."""
    return b.node("ShaderNodeRGB", colour_name(i)).outputs[0] if level.own_colour else tf_colour


def opacity_name(i: int) -> str:
    return f"NPR Level Opacity {i}"


def scale_name(i: int) -> str:
    return f"NPR Level Opacity Scale {i}"


def _scaled(lv: Any) -> bool:
    return lv.opacity_scale != 1.0


def value_name(i: int, socket: str) -> str:
    return f"NPR Level {i} {socket}"


def _parts(level: Any) -> list:
    return [p for p in OPACITY_PARTS if p.acts_on_opacity(getattr(level, p.attr))]


def _numbers(part: Any, settings: Any) -> dict:
    """The part's socket values its opacity nodes read (numbers; a colour is the colour part's)."""
    return {
        name: float(v)
        for name, v in part.socket_values(settings).items()
        if isinstance(v, (int, float)) and not isinstance(v, bool)
    }


def key(look: Any) -> str:
    """Which levels have their own colour and opacity, and which opacity parts: a change rebuilds."""
    return "|".join(
        f"{int(lv.own_colour)}{int(_scaled(lv))}" + "".join(p.structure(getattr(lv, p.attr)) for p in _parts(lv))
        for lv in look.levels
    )


def build(b: TreeBuilder, look: Any, weights: list, tf_alpha: Any, quantities: dict) -> tuple:
    """(base, own): the sample's opacity before the opacity parts, the levels' own opacities mixed by
    their weights (``tf_alpha`` itself when no level has its own), and each level's opacity after its
    opacity parts (None when no level has any). The parts scale the opacity (enhancement lowers it,
    the contours' ink raises it on the lines): where ``base`` is clear the material skips everything
    else, so nothing clear is inked. With parts, each level's
    closure carries its own opacity (``material``), so a level's parts (and the normals and gradient
    they read) are evaluated only for that level's samples."""
    if any(_parts(lv) for lv in look.levels):
        # "Surface": 1 where the density changes (a surface to have a silhouette), 0 in homogeneous
        # tissue, whose normals are the directions of noise
        quantities = dict(quantities, Surface=b.smoothstep(quantities["Gradient"], 0.01, 0.04))
    own, bases = [], []
    for i, lv in enumerate(look.levels):
        alpha = b.value(lv.opacity, opacity_name(i)) if lv.own_colour else tf_alpha
        if _scaled(lv):
            alpha = b.math("MULTIPLY", alpha, b.value(lv.opacity_scale, scale_name(i)))
        bases.append(alpha)
        for part in _parts(lv):
            settings = getattr(lv, part.attr)
            values = {name: b.value(v, value_name(i, name)) for name, v in _numbers(part, settings).items()}
            alpha = b.math("MULTIPLY", alpha, part.opacity(b, values, quantities, settings))
        own.append(alpha)
    return _chain(b, bases, weights, tf_alpha), (None if own == bases else own)


def _chain(b: TreeBuilder, own: list, weights: list, tf_alpha: Any) -> Any:
    """The levels' opacities in the same priority chain as the closures (level 0 over the rest)."""
    if all(a is tf_alpha for a in own):
        return tf_alpha
    alpha = own[-1]
    for i in range(len(own) - 2, -1, -1):
        alpha = b.mix(weights[i], alpha, own[i], data_type="FLOAT")
    return alpha


def apply_level(tree: Any, i: int, level: Any) -> None:
    """Level ``i``'s values: its own colour and opacity, and its opacity parts' parameters."""
    nodes = tree.nodes
    node = nodes.get(colour_name(i))
    if node is not None:
        set_socket(node.outputs[0], tuple(level.colour) + (1.0,))
    node = nodes.get(opacity_name(i))
    if node is not None:
        set_socket(node.outputs[0], float(level.opacity))
    node = nodes.get(scale_name(i))
    if node is not None:
        set_socket(node.outputs[0], float(level.opacity_scale))
    for part in _parts(level):
        for name, v in _numbers(part, getattr(level, part.attr)).items():
            node = nodes.get(value_name(i, name))
            if node is not None:
                set_socket(node.outputs[0], float(v))
