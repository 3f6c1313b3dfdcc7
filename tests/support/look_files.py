# SPDX-License-Identifier: GPL-3.0-or-later
"""Small look files written for a test."""

from __future__ import annotations


def xtoon_look(folder, texture):
    """A look file in ``folder`` with one X-Toon level whose tone texture is ``texture`` (as written)."""
    path = folder / "look.toml"
    path.write_text(f'[[look.levels]]\nname = "bone"\nshading = "XTOON"\n[look.levels.xtoon]\ntexture = "{texture}"\n')
    return path
