# SPDX-License-Identifier: GPL-3.0-or-later
"""The style registry is the one table of styles: the look, the node-group inputs, the panel and the
defaults all come from it."""

from __future__ import annotations

import dataclasses

import pytest

from npr_anatomy_addon.look.levels import LevelStyle
from npr_anatomy_addon.look.model import Look
from shader_nodes import schema
from shader_nodes.effects import EFFECTS
from shader_nodes.styles import COMMON_INPUTS, PARTS, SHADING_STYLES, STYLES


def test_registry_lists_every_style_once():
    assert SHADING_STYLES == ("NONE", "PHONG", "TOON", "TWO_TONE", "HATCHING", "XTOON", "MATCAP")
    fields = {f.name for f in dataclasses.fields(LevelStyle)}
    for key, style in STYLES.items():
        assert style.key == key and style.doc
        if style.params is not None:
            assert style.attr in fields, key
    for part in PARTS:
        assert part.attr in fields


@pytest.mark.parametrize("key", SHADING_STYLES)
def test_group_inputs_come_from_the_parameters_with_their_defaults(key):
    """Each parameter with a socket gives its inputs; the socket defaults are the declared defaults
    (one place: the Phong diffuse is 0.75 in the look and in the node group alike)."""
    style = STYLES[key]
    sockets = style.sockets()
    names = [s[0] for s in sockets]
    common = {s[0] for s in COMMON_INPUTS} | {s[0] for p in PARTS if p.opacity is None for s in p.sockets()}
    assert len(set(names)) == len(names) and not set(names) & common, names
    if style.params is not None:
        assert dict((n, d) for n, _, d in sockets) == style.values(style.params())


def test_known_socket_values():
    toon = STYLES["TOON"]
    vals = toon.values(toon.params(thresholds=[0.5], tones=[0.4, 1.0]))
    assert [vals[f"Threshold {i}"] for i in range(1, 5)] == [0.5, 2.0, 2.0, 2.0]  # unused bands off
    assert [vals[f"Tone {i}"] for i in range(5)] == [0.4, 1.0, 1.0, 1.0, 1.0]
    hatch = STYLES["HATCHING"]
    vals = hatch.values(hatch.params(thresholds=[0.6, 0.3]))
    assert [vals[f"Hatch Threshold {i}"] for i in range(1, 5)] == [0.6, 0.3, -1.0, -1.0]
    assert vals["Ink"] == hatch.params().color and "Hatch Strength" in vals
    assert STYLES["PHONG"].values(STYLES["PHONG"].params())["Diffuse"] == 0.75
    contours, saturation, depth, enhance = PARTS
    assert enhance.opacity and enhance.build is None, "an opacity part: nothing in the level's group"
    on = enhance.socket_values(enhance.params(boundary=True, boundary_blend=0.5))
    assert on["Enhance Boundary Blend"] == 0.5 and on["Enhance Silhouette Blend"] == 0.0
    cue = depth.socket_values(depth.params(cue=True, cue_strength=0.4))
    assert cue["Depth Cue Strength"] == 0.4 and cue["Depth Shift Strength"] == 0.0, "a switch that is off: 0"
    assert {"Depth Cue Color", "Depth Warm", "Depth Cool"} <= set(cue)
    off = contours.socket_values(contours.params(enabled=False))
    assert off["Contour Strength"] == 0.0 and "Contour Gate" in off
    assert saturation.socket_values(saturation.params(saturation=True, saturation_factor=4.0)) == {
        "Saturation Scale": 0.25
    }


def _all_settings_classes():
    from npr_anatomy_addon.look.illustration import Illustration

    seen, todo = [], [Illustration]
    while todo:
        cls = todo.pop()
        if cls in seen:
            continue
        seen.append(cls)
        for _, kind in schema.kinds(cls):
            if isinstance(kind, (schema.Nested, schema.Items)):
                todo.append(kind.cls)
    return seen


def test_every_field_has_a_tooltip():
    """The schema's docs are the panel's tooltips: none may be missing."""
    missing = [
        f"{cls.__name__}.{name}" for cls in _all_settings_classes() for name, doc in schema.docs(cls).items() if not doc
    ]
    assert not missing, missing


def test_effects_registry():
    assert [e.attr for e in EFFECTS] == ["abstraction", "edges"]
    look = Look()
    assert not look.post.enabled and look.post.aux_modes() == set()
    look.post.edges.method, look.post.edges.source = "SOBEL", "DEPTH"
    assert look.post.enabled and look.post.aux_modes() == {"DEPTH"}
    look.post.abstraction.method, look.post.abstraction.where = "KUWAHARA", "CONTEXT"
    assert look.post.aux_modes() == {"DEPTH", "FOCUS_MASK"}
