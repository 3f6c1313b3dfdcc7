# SPDX-License-Identifier: GPL-3.0-or-later
"""Level part: the import's 3D-filtered field (``density_filtered``, ``normal_filtered``) used by a
level instead of the raw one (dissertation fig. 25).

Unlike the other parts it acts before the transfer function, on the material's shared density: the
density is raw + sum_i member_i x use_i x (clamp(filtered, level i's range) - raw), so the filtered
field never carries a sample into another level's densities (no bone-coloured halo around a skull
when only the skin is smoothed). Each level's switch and range are node values (see ``handle``).
"""

from __future__ import annotations

from typing import Any

GRIDS = ("density_filtered", "normal_filtered")


def use_name(i: int) -> str:
    return f"NPR Level Filtered {i}"


def range_names(i: int) -> tuple[str, str]:
    return f"NPR Level Range Lo {i}", f"NPR Level Range Hi {i}"


def build_density(b: Any, raw: Any, weights: list, n_levels: int, filtered_field: Any) -> tuple:
    """(density, share): the blended density and the filtered share (for the normals)."""
    share, rest, delta = None, None, None
    for i in range(n_levels):
        if i < n_levels - 1:
            member = weights[i] if rest is None else b.math("MULTIPLY", rest, weights[i])
            left = b.math("SUBTRACT", 1.0, weights[i])
            rest = left if rest is None else b.math("MULTIPLY", rest, left)
        else:
            member = rest if rest is not None else 1.0
        m = b.math("MULTIPLY", member, b.value(0.0, use_name(i)))
        lo_name, hi_name = range_names(i)
        clamped = b.math("MINIMUM", b.math("MAXIMUM", filtered_field, b.value(0.0, lo_name)), b.value(1.0, hi_name))
        d = b.math("MULTIPLY", m, b.math("SUBTRACT", clamped, raw))
        share = m if share is None else b.math("ADD", share, m)
        delta = d if delta is None else b.math("ADD", delta, d)
    return b.math("ADD", raw, delta), share


def level_range(levels: list, i: int) -> tuple[float, float]:
    """The densities level ``i`` holds (what its filtered density is clamped to, what its "Level
    Position" runs across, 0 to 1, for the lit spheres' style transfer function): up to the next denser
    density level's threshold (label levels hold any density from their own)."""
    if levels[i].labels:
        return levels[i].density_from, 1.0
    denser = [lv.min_density for lv in levels[:i] if not lv.labels]
    return levels[i].min_density, (denser[-1] - 1e-4 if denser else 1.0)


def draw(layout: Any, level_pg: Any, filtered_grids: list, settings: dict) -> None:
    """The level's switch, when the scan has a filtered grid (else how to get one)."""
    if "density_filtered" in filtered_grids:
        layout.prop(
            level_pg,
            "filtered",
            text=f"3D-filtered ({settings.get('filter', '').lower()} r={settings.get('filter_radius', 0):g})",
        )
    else:
        layout.label(text="3D filter: re-import with a 3D filter to use one", icon="INFO")
