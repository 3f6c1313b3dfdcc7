# SPDX-License-Identifier: GPL-3.0-or-later
"""The fast tier (see conftest.py): a package (as ``blender/`` is), so its conftest shadows no other."""
