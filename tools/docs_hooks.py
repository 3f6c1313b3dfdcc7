# SPDX-License-Identifier: GPL-3.0-or-later
"""mkdocs hook (mkdocs.yml ``hooks``): the API reference page names ``npr_anatomy_addon.api``; while
that module is not in this checkout, the page says so instead of failing the strict build."""

from __future__ import annotations

import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_DIRECTIVE = re.compile(r"^::: (npr_anatomy_addon\.[\w.]+)\s*$", re.MULTILINE)


def _module_exists(dotted: str) -> bool:
    base = os.path.join(ROOT, *dotted.split("."))
    return os.path.isfile(base + ".py") or os.path.isfile(os.path.join(base, "__init__.py"))


def on_page_markdown(markdown: str, page, config, files) -> str:
    def keep_or_note(match: re.Match) -> str:
        if _module_exists(match.group(1)):
            return match.group(0)
        return f'!!! note "Not in this checkout"\n    `{match.group(1)}` is not in this version of the code.\n'

    return _DIRECTIVE.sub(keep_or_note, markdown)
