# SPDX-License-Identifier: GPL-3.0-or-later
"""What the sidebar remembers between redraws that is no property of a scan: the looks refused."""

from __future__ import annotations

# scan object name -> why the last Load Look was refused for asking for a file outside its folder
refused: dict = {}
