# SPDX-License-Identifier: GPL-3.0-or-later
"""Volume shader node trees built from Python.

Small builder functions, one per node tree, taking plain values (no Blender properties): the add-on,
the scripts and the tests call the same builders. Each builder returns the datablock it made; each
``update_*`` function changes node values in place (no rebuild).
"""

from . import npr, post
from .dvr import DVR_NODE_NAMES, build_dvr_material, set_transfer_function, update_dvr_material
from .npr import LOOK_KEY, TEXTURE_DIR, build_npr_material, level_values, update_npr_material, xtoon_image

__all__ = ["npr", "post", "DVR_NODE_NAMES", "build_dvr_material", "set_transfer_function", "update_dvr_material",
           "build_npr_material", "update_npr_material", "level_values", "xtoon_image", "LOOK_KEY",
           "TEXTURE_DIR"]
