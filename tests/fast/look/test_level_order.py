# SPDX-License-Identifier: GPL-3.0-or-later
"""Level lists in configs: their documented order, and the lists that are refused in words."""

from __future__ import annotations

import pytest


def test_levels_listed_upwards_are_put_densest_first_and_the_bad_level_lists_are_refused(tmp_path):
    """The documented meaning of a config's level order: levels merge by name and sort themselves densest first
    (the first is the focus); an empty list, or a last level that does not start at 0, is refused in words."""
    from npr_anatomy_addon.look import config_files as config
    from npr_anatomy_addon.look.model import LookError

    path = tmp_path / "up.toml"
    path.write_text(
        '[[look.levels]]\nname = "skin"\nmin_density = 0.0\n[[look.levels]]\nname = "enamel"\nmin_density = 0.9\n'
    )
    assert [lv.name for lv in config.load(path, need_scan=False).look.levels] == ["enamel", "bone", "skin"]
    path.write_text("[look]\nlevels = []\n")
    with pytest.raises(LookError, match=r"up.toml: look.levels: an empty list"):
        config.load(path, need_scan=False)
    path.write_text(
        '[[look.levels]]\nname = "bone"\nenabled = false\n[[look.levels]]\nname = "skin"\nmin_density = 0.5\n'
    )
    with pytest.raises(LookError, match=r"up.toml: .*the last level must start at 0 .*got 0.5"):
        config.load(path, need_scan=False)
