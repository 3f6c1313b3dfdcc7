# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed handle to an NPR material: the nodes other code may touch, by attribute.

``material.build_npr_material`` names its nodes with the names declared here and nowhere else;
updates (``material``, ``lighting``), outputs (EXR layer variants) and tests reach them through
:class:`NprMaterial` instead of spelling node names.
"""

from __future__ import annotations

from .styles import filtered

# The node names of the material's public nodes (the builder and this handle share them).
TRANSFER_FUNCTION = "NPR Transfer Function"
OPACITY_SCALE = "NPR Opacity Scale"
EXTINCTION = "NPR Extinction"
CAMERA = "NPR Camera"
RESOLUTION = "NPR Resolution"
SCAN_CENTRE = "NPR Scan Centre"
SCAN_RADIUS = "NPR Scan Radius"
HEADLIGHT = "NPR Headlight"
LIGHT_AXIS = "NPR Light Axis"
LIGHT_POSITION = "NPR Light Position"
LIGHT_IS_POINT = "NPR Light Is Point"
USE_LIGHT_OBJECT = "NPR Use Light Object"
LAYER_MODE = "NPR Layer Mode"
LOOK_KEY = "npr_anatomy_look"          # the look as applied (JSON), on the material
STYLE_KEY = "npr_anatomy_style"        # a level group's structure (see material.level_structure)
AUX_KEY = "npr_anatomy_aux_layers"     # whether the material has the auxiliary-image branch


def level_name(i: int) -> str:
    return f"NPR Level {i}"


def weight_name(i: int) -> str:
    return f"NPR Level Weight {i}"


def emission_name(i: int) -> str:
    return f"NPR Emission {i}"


class NprMaterial:
    """The nodes of one NPR material (``mat``)."""

    def __init__(self, mat):
        self.material = mat
        self.tree = mat.node_tree
        self.nodes = self.tree.nodes

    @staticmethod
    def is_npr(mat) -> bool:
        return mat is not None and mat.node_tree is not None and TRANSFER_FUNCTION in mat.node_tree.nodes

    @property
    def transfer_function(self):
        """The ColorRamp of the transfer function."""
        return self.nodes[TRANSFER_FUNCTION].color_ramp

    @property
    def opacity_scale(self):
        """The extinction per Blender unit at opacity 1 (a Value node's output socket)."""
        return self.nodes[OPACITY_SCALE].outputs[0]

    @property
    def extinction(self):
        """The per-sample extinction (output socket) that emission and absorption share."""
        return self.nodes[EXTINCTION].outputs[0]

    @property
    def view_distance(self):
        return self.nodes[CAMERA].outputs["View Distance"]

    @property
    def level_count(self) -> int:
        return sum(1 for nd in self.nodes if nd.name.startswith("NPR Level ") and nd.type == "GROUP")

    def level(self, i: int):
        """Level ``i``'s group node (its inputs are the style's parameters)."""
        return self.nodes[level_name(i)]

    def weight(self, i: int):
        """The smoothstep node of level ``i``'s threshold (None for the last level)."""
        return self.nodes.get(weight_name(i))

    def emissions(self) -> list:
        return [nd for nd in self.nodes if nd.name.startswith("NPR Emission ")]

    def filtered_use(self, i: int):
        """Level ``i``'s 3D-filtered switch (Value node), None without a filtered grid."""
        return self.nodes.get(filtered.use_name(i))

    def filtered_range(self, i: int):
        lo, hi = filtered.range_names(i)
        return self.nodes.get(lo), self.nodes.get(hi)

    @property
    def resolution(self):
        return self.nodes[RESOLUTION]

    @property
    def scan_centre(self):
        return self.nodes[SCAN_CENTRE]

    @property
    def scan_radius(self):
        return self.nodes[SCAN_RADIUS]

    @property
    def headlight(self):
        return self.nodes[HEADLIGHT]

    @property
    def light_axis(self):
        return self.nodes[LIGHT_AXIS]

    @property
    def light_position(self):
        return self.nodes[LIGHT_POSITION]

    @property
    def light_is_point(self):
        return self.nodes[LIGHT_IS_POINT].outputs[0]

    @property
    def use_light_object(self):
        return self.nodes[USE_LIGHT_OBJECT].outputs[0]

    @property
    def has_aux(self) -> bool:
        return bool(self.tree.get(AUX_KEY, 0))

    @property
    def layer_mode(self):
        """The View Layer attribute node the auxiliary branch reads (None without it)."""
        return self.nodes.get(LAYER_MODE)
