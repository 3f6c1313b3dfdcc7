# SPDX-License-Identifier: GPL-3.0-or-later
"""Looks that bring a whole-head MRI's brain into focus: the brain mask they ask for, and their fallback.

A look with ``brain_mask`` on asks the import to find the brain (``volume.brain_mask``: the label
``brain``); its focus level then shows that label (``labels = "brain"``), and ghosting or a cutaway
open the scalp and the skull around it. On a scan where no brain was found (a CT, a skull-stripped
brain, a scan of something else: the import said why in one line), a level that shows only the brain
becomes the density level its threshold (``at``) and minimum depth describe, with ``FALLBACK_DEPTH``
when it has none: the tissue of the brain's densities deeper than the scalp, the look such scans had
before the mask.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

from ..io.scan_info import ScanInfo
from ..volume.brain_mask import LABEL as BRAIN

FALLBACK_DEPTH = 12.0  # mm below the head's surface: deeper than the scalp and the skull of an adult


def import_settings(look: Any, settings: Any) -> Any:
    """The import settings a look needs: ``settings`` with the brain mask on when the look asks for it."""
    if look is not None and look.brain_mask and not settings.brain_mask:
        return dataclasses.replace(settings, brain_mask=True)
    return settings


def _brain_only(level: Any) -> bool:
    return level.labels.strip().lower() == BRAIN


def fallback(look: Any, meta: dict) -> Any:
    """``look`` as it is drawn on the scan of ``meta``: itself where the scan has the brain label (or the look
    shows no brain level, or does not ask for the mask), else a copy whose brain levels are density levels
    (see the module's docs)."""
    if not look.brain_mask or not any(_brain_only(lv) for lv in look.levels):
        return look
    if BRAIN in ScanInfo(meta).label_names.values():
        return look
    out = copy.copy(look)
    out.levels = [copy.copy(lv) for lv in look.levels]
    for lv in out.levels:
        if _brain_only(lv):
            lv.labels = ""
            lv.min_depth = lv.min_depth or FALLBACK_DEPTH
    return out
