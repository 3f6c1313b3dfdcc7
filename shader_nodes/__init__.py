# SPDX-License-Identifier: GPL-3.0-or-later
"""Volume and compositor node trees built from Python, and the schema and style registry they are
built from.

The lower layer of the add-on: nothing here imports `npr_anatomy_addon`.

Pure (no Blender): `schema` (field kinds), `styles` (one module per shading style and level part).
Blender-facing: `build` (a small tree builder), `material` (the NPR material), `handle` (the
typed handle to its nodes), `lighting`, `images` (tone textures), `aux_layers` (the material's
auxiliary images), `dvr` (plain DVR), `post` (the image-space compositor stack). Builders
take plain values and return the datablock they made; `update_*` functions change node values in
place. This `__init__` imports nothing, so the pure
modules load without `bpy`.
"""
