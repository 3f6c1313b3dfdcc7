# SPDX-License-Identifier: GPL-3.0-or-later
"""Label levels in the material: membership from label grids, hidden labels, ghosting.

The grids and their layout come from ``npr_anatomy_addon.volume.label_grids`` through the material's
``meta["label_layout"]``: ``{"key": ..., "levels": {"i": [grid, channel]}, "hidden": [grid, channel],
"ghost": [grid, channel]}``. A label level's weight is ``smoothstep(membership, 0.3, 0.7)`` (0.5 is the
smoothed label surface) times its density gate (a smoothstep at its ``density_from``; 1 at 0). A level
with a ``min_depth`` (label or density level) has its weight times a smoothstep of the depth below the
body's surface (``"depth": [grid, channel]``, mm) at that depth. The levels' weights then mix colour
and closures as for density levels: a level takes a sample before the levels after it.

Opacity (after ``level_opacity``, where a level with ``own_colour`` has its own): hidden labels make
their voxels clear; ghosting multiplies the context's opacity by ``1 - ghosting x near`` (near: 1 within
the ghost radius of the focus labels, fading out over half as far again).
"""

from __future__ import annotations

from typing import Any

from .build import TreeBuilder, set_socket
from .handle import weight_name

KEY = "npr_label_levels"  # the structure the tree was built for (see ``key``)
GHOSTING = "NPR Ghosting"
MEMBER_LO, MEMBER_HI = 0.3, 0.7


def gate_name(i: int) -> str:
    """A label level's (or deep level's) density gate (the level's weight node, ``weight_name(i)``,
    multiplies it in)."""
    return f"NPR Level Gate {i}"


def depth_name(i: int) -> str:
    """A level's depth gate: a smoothstep of the depth below the body's surface at its ``min_depth``."""
    return f"NPR Level Depth {i}"


DEPTH_BLEND = 1.5  # mm each side of a level's minimum depth: the depth gate's smooth edge


def key(look: Any, meta: dict) -> str:
    """What decides the tree's structure here: which levels are label levels, and the label grids'
    layout. A change rebuilds the material."""
    lay = meta.get("label_layout") or {}
    flags = "".join(f"{int(bool(lv.labels))}{int(_deep(lv, meta))}" for lv in look.levels)
    return f"{flags}:{lay.get('key', '')}:{int('ghost' in lay)}:{int('hidden' in lay)}"


class Channels:
    """One attribute node per label grid, one Separate XYZ per grid: channel sockets on demand."""

    def __init__(self, b: TreeBuilder) -> None:
        self.b, self.split = b, {}

    def __call__(self, where: list) -> Any:
        grid, ch = where
        if grid not in self.split:
            sep = self.b.node("ShaderNodeSeparateXYZ")
            self.b.feed(sep.inputs[0], self.vector(grid))
            self.split[grid] = sep
        return self.split[grid].outputs[ch]

    def vector(self, grid: str) -> Any:
        """The grid's three channels as one vector."""
        name = f"NPR {grid}"
        attr = self.b.tree.nodes.get(name) or self.b.node(
            "ShaderNodeAttribute", name, attribute_type="GEOMETRY", attribute_name=grid
        )
        return attr.outputs["Vector"]

    def vectors(self, where: list) -> list:
        """Channels in threes (``where``: [grid, channel] pairs) as vectors: a grid's own vector where the
        three are its channels in order (no Separate / Combine nodes), else combined."""
        out = []
        for k in range(0, len(where), 3):
            part = where[k : k + 3]
            grid = part[0][0]
            if [list(w) for w in part] == [[grid, 0], [grid, 1], [grid, 2]]:
                out.append(self.vector(grid))
            else:
                out.append(self.b.combine(*[self(w) for w in part]))
        return out


def _deep(lv: Any, meta: dict) -> bool:
    return lv.min_depth > 0 and "depth" in (meta.get("label_layout") or {})


def weights(b: TreeBuilder, look: Any, meta: dict, raw: Any, chan: Channels) -> list:
    """Each level's weight but the last's, from the node named ``weight_name(i)`` (what the EXR's level
    layers read): a density smoothstep (whose range ``apply`` sets), or for label levels the label
    membership times a density gate (``gate_name(i)``); with a minimum depth (``depth_name(i)``, on the
    depth below the body's surface) times that too, the density smoothstep then its gate."""
    lay = meta.get("label_layout") or {}
    out = []
    for i, lv in enumerate(look.levels[:-1]):
        factors = []
        if lv.labels and str(i) in lay.get("levels", {}):
            factors.append(b.smoothstep(chan(lay["levels"][str(i)]), MEMBER_LO, MEMBER_HI))
        if _deep(lv, meta):
            factors.append(b.smoothstep(chan(lay["depth"]), 0.0, 1.0, name=depth_name(i)))
        if not factors:
            out.append(b.smoothstep(raw, 0.0, 1.0, name=weight_name(i)))
            continue
        w = b.smoothstep(raw, 0.0, 1.0, name=gate_name(i))
        for k, f in enumerate(factors):
            w = b.math("MULTIPLY", w, f, name=weight_name(i) if k == len(factors) - 1 else None)
        out.append(w)
    return out


def clear(b: TreeBuilder, look: Any, meta: dict, weights_: list, alpha: Any, chan: Channels) -> Any:
    """The opacity after hidden labels (their voxels clear) and ghosting (``alpha`` itself without)."""
    lay = meta.get("label_layout") or {}
    if "hidden" in lay:
        keep = b.math("SUBTRACT", 1.0, b.smoothstep(chan(lay["hidden"]), MEMBER_LO, MEMBER_HI))
        alpha = b.math("MULTIPLY", alpha, keep)
    if "ghost" in lay and weights_:
        context = b.math("SUBTRACT", 1.0, weights_[0])
        fade = b.math("MULTIPLY", b.math("MULTIPLY", chan(lay["ghost"]), context), b.value(0.0, GHOSTING))
        alpha = b.math("MULTIPLY", alpha, b.math("SUBTRACT", 1.0, fade))
    return alpha


def apply(tree: Any, look: Any) -> None:
    """The values: the ghosting strength, the levels' thresholds (label levels': their density gates)."""
    nodes = tree.nodes
    half = look.level_blend / 2
    for i, lv in enumerate(look.levels):
        d = nodes.get(depth_name(i))
        if d is not None:
            set_socket(d.inputs["From Min"], lv.min_depth - DEPTH_BLEND)
            set_socket(d.inputs["From Max"], lv.min_depth + DEPTH_BLEND)
        w = nodes.get(gate_name(i)) or nodes.get(weight_name(i))
        if w is None:
            continue
        threshold = lv.density_from if lv.labels else lv.min_density
        if lv.labels and threshold <= 0.0:  # no gate: the whole label
            set_socket(w.inputs["From Min"], -2.0)
            set_socket(w.inputs["From Max"], -1.0)
        else:
            set_socket(w.inputs["From Min"], threshold - half)
            set_socket(w.inputs["From Max"], threshold + half + 1e-6)
    node = nodes.get(GHOSTING)
    if node is not None:
        set_socket(node.outputs[0], float(look.labels.ghosting))
