# SPDX-License-Identifier: GPL-3.0-or-later
"""A small helper for writing node trees in Python: nodes laid out in columns, constants or sockets
accepted wherever an input goes."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import bpy

if TYPE_CHECKING:
    from bpy.stub_internal.rna_enums import IdTypeItems


class TreeBuilder:
    def __init__(self, tree: bpy.types.NodeTree) -> None:
        self.tree = tree
        self.nodes = tree.nodes
        self.links = tree.links
        self._col = 0
        self._row = 0

    # layout: callers move to a new column with ``column()``; nodes stack downwards
    def column(self) -> None:
        self._col += 1
        self._row = 0

    def node(self, idname: str, name: str | None = None, **props) -> Any:
        """A new node of the type ``idname`` names (typed Any: its properties and sockets depend on that
        name, and bpy's types know only the base Node's)."""
        n = self.nodes.new(idname)
        if name:
            n.name = n.label = name
        for k, v in props.items():
            setattr(n, k, v)
        n.location = (self._col * 220, -self._row * 180)
        self._row += 1
        return n

    def feed(self, socket: Any, value: Any) -> None:
        """Link ``value`` into ``socket`` when it is a socket, else set it as the socket's value."""
        if isinstance(value, bpy.types.NodeSocket):
            self.links.new(value, socket)
        elif value is not None:
            if socket.type == "RGBA" and len(value) == 3:
                value = (*value, 1.0)
            socket.default_value = value

    def math(
        self, op: str, a: Any, b: Any = 0.0, c: Any = None, clamp: bool = False, name: str | None = None
    ) -> bpy.types.NodeSocket:
        n = self.node("ShaderNodeMath", name, operation=op, use_clamp=clamp)
        self.feed(n.inputs[0], a)
        self.feed(n.inputs[1], b)
        if c is not None:
            self.feed(n.inputs[2], c)
        return n.outputs[0]

    def vmath(self, op: str, a: Any, b: Any = None, c: Any = None, scale: Any = None, name: str | None = None) -> Any:
        n = self.node("ShaderNodeVectorMath", name, operation=op)
        self.feed(n.inputs[0], a)
        if b is not None:
            self.feed(n.inputs[1], b)
        if c is not None:
            self.feed(n.inputs[2], c)
        if scale is not None:
            self.feed(n.inputs["Scale"], scale)
        return n.outputs["Value"] if op in ("DOT_PRODUCT", "LENGTH", "DISTANCE") else n.outputs["Vector"]

    def mix(
        self,
        fac: Any,
        a: Any,
        b: Any,
        data_type: str = "RGBA",
        blend: str = "MIX",
        clamp: bool = False,
        name: str | None = None,
    ) -> Any:
        n = self.node("ShaderNodeMix", name, data_type=data_type, blend_type=blend, clamp_result=clamp)
        sockets = {"RGBA": (0, 6, 7, 2), "VECTOR": (0, 4, 5, 1), "FLOAT": (0, 2, 3, 0)}[data_type]
        self.feed(n.inputs[sockets[0]], fac)
        self.feed(n.inputs[sockets[1]], a)
        self.feed(n.inputs[sockets[2]], b)
        return n.outputs[sockets[3]]

    def combine(self, x: Any, y: Any, z: Any, name: str | None = None) -> Any:
        n = self.node("ShaderNodeCombineXYZ", name)
        for s, v in zip(n.inputs, (x, y, z)):
            self.feed(s, v)
        return n.outputs[0]

    def smoothstep(self, value: Any, lo: float, hi: float, name: str | None = None) -> bpy.types.NodeSocket:
        n = self.node("ShaderNodeMapRange", name, interpolation_type="SMOOTHSTEP", clamp=True)
        self.feed(n.inputs["Value"], value)
        self.feed(n.inputs["From Min"], lo)
        self.feed(n.inputs["From Max"], hi)
        return n.outputs["Result"]

    def value(self, v: float, name: str | None = None) -> bpy.types.NodeSocket:
        n = self.node("ShaderNodeValue", name)
        n.outputs[0].default_value = v
        return n.outputs[0]


def new_group(name: str, inputs: list, outputs: list) -> tuple:
    """A shader node group with the given (name, socket_type, default) inputs and (name, type) outputs."""
    tree = bpy.data.node_groups.new(name, "ShaderNodeTree")
    for sock_name, sock_type, default in inputs:
        s: Any = interface(tree).new_socket(sock_name, in_out="INPUT", socket_type=sock_type)  # of sock_type
        if default is not None:
            s.default_value = (*default, 1.0) if sock_type == "NodeSocketColor" and len(default) == 3 else default
        if sock_type == "NodeSocketFloat":
            s.min_value, s.max_value = -1e6, 1e6
    for sock_name, sock_type in outputs:
        interface(tree).new_socket(sock_name, in_out="OUTPUT", socket_type=sock_type)
    gin = tree.nodes.new("NodeGroupInput")
    gin.location = (-300, 0)
    gout = tree.nodes.new("NodeGroupOutput")
    gout.location = (2400, 0)
    return tree, gin, gout


def interface(tree: bpy.types.NodeTree) -> bpy.types.NodeTreeInterface:
    """A group's interface (bpy's types allow None: only a group tree has one)."""
    if tree.interface is None:
        raise TypeError(f"node tree {tree.name!r} has no interface")
    return tree.interface


def material_tree(mat: bpy.types.Material) -> bpy.types.ShaderNodeTree:
    """The material's node tree (Blender < 5 creates it on demand: ``use_nodes``)."""
    if mat.node_tree is None:
        mat.use_nodes = True
    if mat.node_tree is None:
        raise TypeError(f"material {mat.name!r} has no node tree")
    return mat.node_tree


def _new_driver(socket: bpy.types.NodeSocket) -> tuple[bpy.types.FCurve, bpy.types.Driver]:
    """A fresh driver of ``socket.default_value``: one property, so one F-curve (with its driver)."""
    socket.driver_remove("default_value")
    fc = socket.driver_add("default_value")
    assert isinstance(fc, bpy.types.FCurve) and fc.driver is not None
    return fc, fc.driver


def add_driver(
    socket: bpy.types.NodeSocket,
    id_type: IdTypeItems,
    target: Any,
    path: str,
    expression: str | None = None,
    extra: tuple = (),
) -> Any:
    """Drive ``socket.default_value`` by ``target``'s property ``path`` (variable ``a``; ``extra``:
    more (name, path) variables of the same target for ``expression``)."""
    fc, d = _new_driver(socket)
    d.type = "SCRIPTED" if expression else "AVERAGE"
    for var_name, var_path in (("a", path),) + tuple(extra):
        var = d.variables.new()
        var.name = var_name
        var.type = "SINGLE_PROP"
        var.targets[0].id_type = id_type
        var.targets[0].id = target
        var.targets[0].data_path = var_path
    if expression:
        d.expression = expression
    return fc


def add_scale_driver(socket: bpy.types.NodeSocket, obj: bpy.types.Object) -> Any:
    """Drive ``socket.default_value`` by ``obj``'s world-space scale (the average of its axes, parents
    included): a plain driver variable, so it evaluates without Python scripts allowed."""
    fc, d = _new_driver(socket)
    d.type = "AVERAGE"
    var = d.variables.new()
    var.name = "s"
    var.type = "TRANSFORMS"
    target = var.targets[0]
    target.id = obj
    target.transform_type = "SCALE_AVG"
    target.transform_space = "WORLD_SPACE"
    return fc


def driver_target(tree: bpy.types.NodeTree, socket: bpy.types.NodeSocket) -> Any:
    """The ID the first variable of ``socket``'s driver reads (None without a driver)."""
    ad = tree.animation_data
    if ad is None:
        return None
    path = socket.path_from_id("default_value")
    for fc in ad.drivers:
        if fc.data_path == path and fc.driver is not None and fc.driver.variables:
            return fc.driver.variables[0].targets[0].id
    return None


def set_socket(socket: Any, value: Any) -> None:
    """Set a socket's value only when it differs (colours take 3 or 4 components)."""
    if socket.type == "RGBA":
        value = (*value, 1.0) if len(value) == 3 else tuple(value)
        if tuple(socket.default_value) != tuple(value):
            socket.default_value = value
    elif socket.type == "VECTOR":
        socket.default_value = value
    elif socket.default_value != value:
        socket.default_value = value
