# SPDX-License-Identifier: GPL-3.0-or-later
"""The fast tier (see conftest.py): a package so its conftest does not shadow tests/conftest.py."""
