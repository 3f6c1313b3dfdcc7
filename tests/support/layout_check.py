# SPDX-License-Identifier: GPL-3.0-or-later
"""A layout that checks what a panel's draw() asks for, for headless tests.

Headless Blender has no window, so no real ``UILayout`` exists. This records every call a draw()
makes and checks each against Blender's own RNA: the property exists on the data it is drawn from,
the operator and menu are registered, an operator property being set exists. A typo in a property
name, a missing operator or a draw() that raises for some style fails the test.
"""

from __future__ import annotations

import bpy


class LayoutError(AssertionError):
    pass


def _check_prop(data, name, where):
    if data is None:
        raise LayoutError(f"{where}: drawing {name!r} of None")
    rna = getattr(data, "bl_rna", None)
    if rna is None or name not in rna.properties:
        raise LayoutError(f"{where}: {type(data).__name__} has no property {name!r}")
    return rna.properties[name].description


class OperatorProps:
    def __init__(self, idname):
        mod, name = idname.split(".")
        op = getattr(getattr(bpy.ops, mod), name)
        try:
            rna = op.get_rna_type()
        except KeyError:
            raise LayoutError(f"operator {idname} is not registered") from None
        object.__setattr__(self, "_props", set(rna.properties.keys()))
        object.__setattr__(self, "idname", idname)

    def __setattr__(self, key, value):
        if key not in self._props:
            raise LayoutError(f"operator {self.idname} has no property {key!r}")
        object.__setattr__(self, key, value)


class Layout:
    """Records ``calls`` (shared by a layout and all its sub-layouts)."""

    def __init__(self, calls=None):
        object.__setattr__(self, "calls", [] if calls is None else calls)

    def __setattr__(self, key, value):  # use_property_split, alert, enabled, scale_y, ...
        if key not in {
            "use_property_split",
            "use_property_decorate",
            "alert",
            "enabled",
            "active",
            "scale_x",
            "scale_y",
            "alignment",
            "operator_context",
            "emboss",
        }:
            raise LayoutError(f"UILayout has no attribute {key!r}")
        object.__setattr__(self, key, value)

    def _sub(self, *args, **kw):
        return Layout(self.calls)

    row = column = box = split = column_flow = grid_flow = _sub

    def _record(self, data, name, where):
        if not _check_prop(data, name, where):
            self.calls.append(("no tooltip", type(data).__name__, name))
        self.calls.append(("prop", type(data).__name__, name))

    def prop(self, data, name, **kw):
        if not _check_prop(data, name, "prop"):
            self.calls.append(("no tooltip", type(data).__name__, name))
        if "index" in kw:
            length = data.bl_rna.properties[name].array_length
            if not 0 <= kw["index"] < length:
                raise LayoutError(f"prop {name!r}: index {kw['index']} outside 0..{length - 1}")
        self.calls.append(("prop", type(data).__name__, name))

    def prop_search(self, data, name, search_data, search_name, **kw):
        _check_prop(search_data, search_name, "prop_search")
        self._record(data, name, "prop_search")

    def template_icon_view(self, data, name, **kw):
        self._record(data, name, "template_icon_view")

    def template_list(self, listtype, list_id, data, name, active_data, active_name, **kw):
        if not hasattr(bpy.types, listtype):
            raise LayoutError(f"UIList {listtype} is not registered")
        _check_prop(data, name, "template_list")
        _check_prop(active_data, active_name, "template_list")
        self.calls.append(("list", listtype, name))

    def template_color_ramp(self, data, name, expand=False):
        if getattr(data, name, None) is None or not hasattr(getattr(data, name), "elements"):
            raise LayoutError(f"template_color_ramp: {data!r}.{name} is not a colour ramp")
        self.calls.append(("color_ramp", name))

    def template_icon(self, icon_value=0, scale=1.0):
        if not isinstance(icon_value, int):
            raise LayoutError(f"template_icon: icon_value {icon_value!r} is not an int")
        self.calls.append(("icon", icon_value))

    def operator(self, idname, **kw):
        self.calls.append(("operator", idname, kw))
        props = OperatorProps(idname)
        mod, name = idname.split(".")
        if not getattr(getattr(bpy.ops, mod), name).get_rna_type().description:
            self.calls.append(("no tooltip", "operator", idname))
        return props

    def operator_menu_enum(self, idname, property, **kw):
        props = self.operator(idname, **kw)
        if property not in props._props:
            raise LayoutError(f"operator_menu_enum: {idname} has no property {property!r}")
        return props

    def menu(self, idname, **kw):
        if not hasattr(bpy.types, idname):
            raise LayoutError(f"menu {idname} is not registered")
        self.calls.append(("menu", idname))

    def label(self, text="", **kw):
        self.calls.append(("label", text))

    def separator(self, **kw):
        pass

    def untold(self) -> set:
        """(owner, property) of every drawn property or operator without a tooltip."""
        return {(c[1], c[2]) for c in self.calls if c[0] == "no tooltip"}

    def props_drawn(self) -> set:
        return {c[2] for c in self.calls if c[0] == "prop"}

    def operators_drawn(self) -> set:
        return {c[1] for c in self.calls if c[0] == "operator"}

    def texts(self) -> list:
        return [c[1] for c in self.calls if c[0] == "label"]


class _Self:
    def __init__(self, layout):
        self.layout = layout


def draw(cls, context) -> Layout:
    """Run ``cls.draw`` (a Panel or Menu class) with a checking layout; returns the layout."""
    layout = Layout()
    if hasattr(cls, "poll") and not cls.poll(context):
        return layout
    cls.draw(_Self(layout), context)
    return layout
