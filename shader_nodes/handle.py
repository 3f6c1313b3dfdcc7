# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed handle to an NPR material: the nodes other code may touch, by attribute.

``material.build_npr_material`` names its nodes with the names declared here and nowhere else;
updates (``material``, ``lighting``), outputs (EXR layer variants) and tests reach them through
:class:`NprMaterial` instead of spelling node names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .styles import filtered

if TYPE_CHECKING:
    import bpy

# The node names of the material's public nodes (the builder and this handle share them).
TRANSFER_FUNCTION = "NPR Transfer Function"
OPACITY_SCALE = "NPR Opacity Scale"
EXTINCTION = "NPR Extinction"
CAMERA = "NPR Camera"
RESOLUTION = "NPR Resolution"
SCAN_CENTRE = "NPR Scan Centre"
SCAN_RADIUS = "NPR Scan Radius"
SCAN_SCALE = "NPR Scan Scale"
HEADLIGHT = "NPR Headlight"
LIGHT_AXIS = "NPR Light Axis"
LIGHT_POSITION = "NPR Light Position"
LIGHT_IS_POINT = "NPR Light Is Point"
USE_LIGHT_OBJECT = "NPR Use Light Object"
LAYER_MODE = "NPR Layer Mode"
LOOK_KEY = "npr_anatomy_look"  # the look as applied (JSON), on the material
STYLE_KEY = "npr_anatomy_style"  # a level group's structure (see material.level_structure)
AUX_KEY = "npr_anatomy_aux_layers"  # whether the material has the auxiliary-image branch


def level_name(i: int) -> str:
    return f"NPR Level {i}"


def weight_name(i: int) -> str:
    return f"NPR Level Weight {i}"


def emission_name(i: int) -> str:
    return f"NPR Emission {i}"


def _node(name: str, doc: str) -> property:
    return property(lambda self: self.nodes[name], doc=doc)


def _value(name: str, doc: str) -> property:
    return property(lambda self: self.nodes[name].outputs[0], doc=doc)


class NprMaterial:
    """The nodes of one NPR material (``mat``)."""

    resolution = _node(RESOLUTION, "Combine XYZ of the render size (driven by the scene)")
    scan_centre = _node(SCAN_CENTRE, "Combine XYZ of the scan's centre (object space)")
    scan_radius = _node(SCAN_RADIUS, "Combine XYZ whose x is the scan's radius (object space)")
    scan_scale = _value(SCAN_SCALE, "The scan object's world scale (driven by the object: ``bind_object``)")
    headlight = _node(HEADLIGHT, "Combine XYZ of the headlight direction (camera space)")
    light_axis = _node(LIGHT_AXIS, "Combine XYZ of a sun's axis (driven by the light object)")
    light_position = _node(LIGHT_POSITION, "Combine XYZ of a light's position (driven by the light object)")
    light_is_point = _value(LIGHT_IS_POINT, "1: the light object shines from its position, 0: along its axis")
    use_light_object = _value(USE_LIGHT_OBJECT, "1: lit by the light object, 0: by the headlight")
    opacity_scale = _value(OPACITY_SCALE, "The extinction per Blender unit at opacity 1")
    extinction = property(
        lambda self: self.nodes[EXTINCTION].outputs[0],
        doc="The per-sample extinction that emission and absorption share (with the levels' "
        "own opacities, ``level_opacity``: its factor on each level's)",
    )

    def __init__(self, mat: Any) -> None:
        self.material = mat
        self.tree = mat.node_tree
        self.nodes = self.tree.nodes

    @property
    def transfer_function(self) -> Any:
        """The ColorRamp of the transfer function."""
        return self.nodes[TRANSFER_FUNCTION].color_ramp

    @property
    def transfer_function_node(self) -> Any:
        """The node holding it (what the panel's colour ramp widget draws)."""
        return self.nodes[TRANSFER_FUNCTION]

    @property
    def view_distance(self) -> Any:
        return self.nodes[CAMERA].outputs["View Distance"]

    @property
    def level_count(self) -> int:
        return sum(1 for nd in self.nodes if nd.name.startswith("NPR Level ") and nd.type == "GROUP")

    def level(self, i: int) -> bpy.types.ShaderNodeGroup:
        """Level ``i``'s group node (its inputs are the style's parameters)."""
        return self.nodes[level_name(i)]

    def weight(self, i: int) -> Any:
        """The node whose first output is level ``i``'s weight (None for the last level): the smoothstep of
        its threshold, or for a label level its membership times its density gate."""
        return self.nodes.get(weight_name(i))

    def emissions(self) -> list:
        return [nd for nd in self.nodes if nd.name.startswith("NPR Emission ")]

    def filtered_use(self, i: int) -> Any:
        """Level ``i``'s 3D-filtered switch (Value node), None without a filtered grid."""
        return self.nodes.get(filtered.use_name(i))

    def filtered_range(self, i: int) -> tuple:
        lo, hi = filtered.range_names(i)
        return self.nodes.get(lo), self.nodes.get(hi)

    @property
    def has_aux(self) -> bool:
        return bool(self.tree.get(AUX_KEY, 0))

    @property
    def layer_mode(self) -> Any:
        """The View Layer attribute node the auxiliary branch reads (None without it)."""
        return self.nodes.get(LAYER_MODE)
