# SPDX-License-Identifier: GPL-3.0-or-later
"""Field kinds check, normalise and name what is wrong; settings round-trip."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from shader_nodes import schema
from shader_nodes.schema import LookError


@dataclass
class Sample(schema.Settings):
    x: float = schema.num(0.5, 0.0, 1.0, "x")
    n: int = schema.integer(2, 1, 4, "n")
    c: tuple = schema.colour((1.0, 0.5, 0.0), "c")
    f: bool = schema.flag(False, "f")
    k: str = schema.choice("A", ("A", "B"), "k")
    v: list = schema.vector(lambda: [0.1, 0.2], 3, 0.0, 1.0, "v")


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("x", 1.5, "x: 1.5 is out of range [0, 1]"),
        ("x", "a", "x: expected a number, got 'a'"),
        ("x", float("nan"), "x: expected a number"),
        ("x", True, "x: expected a number, got True"),
        ("n", 2.0, "n: expected a whole number from 1 to 4, got 2.0"),
        ("c", [1, 2], "c: expected a colour of 3 components"),
        ("c", [0.1, 0.2, 3], "c: 3 is out of range"),
        ("f", 1, "f: expected true or false, got 1"),
        ("k", "C", "k: 'C' is not one of A, B"),
        ("v", [0.1, 0.2, 0.3, 0.4], "v: expected 1 to 3 numbers"),
    ],
)
def test_bad_values_are_named(key, value, message):
    with pytest.raises(LookError) as err:
        Sample.from_dict({key: value}, "sample")
    assert f"sample.{message}" in str(err.value)


def test_unknown_keys_and_normalisation():
    with pytest.raises(LookError, match=r"sample: unknown key\(s\) 'y'; known keys: x, n, c, f, k, v"):
        Sample.from_dict({"y": 1}, "sample")
    s = Sample.from_dict({"x": 1, "c": [1, 0, 0]})
    assert s.x == 1.0 and isinstance(s.x, float) and s.c == (1.0, 0.0, 0.0)
    assert Sample.from_dict(s.to_dict()).to_dict() == s.to_dict()


def test_nested_errors_carry_the_path():
    from npr_anatomy_addon.look.model import Look

    with pytest.raises(LookError, match=r"look\.transfer_function\.skin\.center: 2 is out of range"):
        Look.from_dict({"transfer_function": {"skin": {"center": 2}}}, "look")
    with pytest.raises(LookError, match=r"look\.levels: expected 1 to 8 levels"):
        Look.from_dict({"levels": [{"name": f"l{i}", "min_density": 0.9 - i / 10} for i in range(7)]}, "look")
    with pytest.raises(LookError, match=r"look\.levels\[0\]: each table needs a name"):
        Look.from_dict({"levels": [{"shading": "TOON"}]}, "look")
    with pytest.raises(LookError, match=r"extra_points: expected 0 to 16 items"):
        Look.from_dict({"transfer_function": {"extra_points": [{}] * 17}})


def test_a_short_table_changes_only_what_it_names():
    """A nested table starts from the default it replaces (the default skin peak, not Peak()),
    levels merge by name, enabled = false drops one, and new levels sort densest first."""
    from npr_anatomy_addon.look.model import Look

    default = Look()
    look = Look.from_dict(
        {"transfer_function": {"skin": {"opacity": 0.15}}, "levels": [{"name": "bone", "shading": "TOON"}]}
    )
    assert look.transfer_function.skin.opacity == 0.15
    assert look.transfer_function.skin.center == default.transfer_function.skin.center
    assert [lv.name for lv in look.levels] == ["bone", "skin"]
    assert look.levels[0].shading == "TOON" and look.levels[0].contours == default.levels[0].contours
    assert look.levels[1].to_dict() == default.levels[1].to_dict()
    three = Look.from_dict({"levels": [{"name": "teeth", "min_density": 0.9, "shading": "HATCHING"}]})
    assert [lv.name for lv in three.levels] == ["teeth", "bone", "skin"]
    one = Look.from_dict({"levels": [{"name": "skin", "enabled": False}, {"name": "bone", "min_density": 0.0}]})
    assert [lv.name for lv in one.levels] == ["bone"]
    with pytest.raises(LookError, match="levels: names must differ"):
        Look(levels=[Look().levels[0], Look().levels[0]]).validate()


def test_difference_is_what_a_short_file_holds():
    from npr_anatomy_addon.look.model import Look

    look = Look.from_dict(
        {
            "levels": [
                {"name": "teeth", "min_density": 0.9},
                {"name": "skin", "enabled": False},
                {"name": "bone", "min_density": 0.0, "shading": "TOON"},
            ]
        }
    )
    diff = schema.difference(look.to_dict(), Look().to_dict(), Look)
    assert diff == {
        "levels": [
            {"name": "teeth", "min_density": 0.9},
            {"name": "bone", "min_density": 0.0, "shading": "TOON"},
            {"name": "skin", "enabled": False},
        ]
    }
    assert Look.from_dict(diff).to_dict() == look.to_dict()
    assert schema.difference(Look().to_dict(), Look().to_dict(), Look) == {}
