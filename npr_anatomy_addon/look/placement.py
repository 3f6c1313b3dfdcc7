# SPDX-License-Identifier: GPL-3.0-or-later
"""A look placed on one scan: whether it fits the scan's kind, and its peaks and level thresholds put on
the scan's tissue classes or values (``at``), label colours from the segmentation, shift and stretch."""

from __future__ import annotations

import copy

from ..io import tissue_classes
from ..io.label_maps import select
from ..io.scan_info import ScanInfo
from .levels import LevelStyle
from .model import Look, LookError
from .transfer import PEAKS, placed_points, shift_and_stretch

MRI_LOOKS = ("MRI", "MRI_T1", "MRI_T2")


def kind_unknown(meta: dict) -> bool:
    """Whether the scan of ``meta`` is OTHER because nothing said what it is (a NIfTI or MetaImage has no
    modality tag, and the import's modality was AUTO), not because the user said so."""
    return meta.get("modality", "OTHER") == "OTHER" and (meta.get("settings") or {}).get("modality", "AUTO") == "AUTO"


def modality_note(look: Look, meta: dict, scan: str = "") -> str:
    """One line when a look made for MRI is applied to a scan whose kind is not known (it applies: such files
    are mostly MRI, and refusing them would make MRI looks useless on NIfTI files); "" otherwise."""
    if look.modality in MRI_LOOKS and kind_unknown(meta):
        return (
            f"{scan or meta.get('name', 'the scan')}: the look is made for {look.modality} scans and this "
            "scan's kind is not known (no modality tag): applied as one; if it is not, set the modality when "
            "importing it"
        )
    return ""


def fits(look_modality: str, scan_modality: str) -> bool:
    """Whether a look for ``look_modality`` applies to a scan of ``scan_modality`` (a scan of unknown kind:
    ``placed`` also applies MRI looks, with ``modality_note``)."""
    if look_modality in ("ANY", scan_modality):
        return True
    return (look_modality == "MRI" and scan_modality.startswith("MRI")) or (
        look_modality == "CT" and scan_modality == "CTA"
    )


def _segmentation_colour(level: LevelStyle, meta: dict) -> None:
    """A label level's own colour from the segmentation's colour of its first label that has one."""
    info = ScanInfo(meta)
    colours = info.label_colours
    for i in sorted(select(info.label_names, level.labels)):
        if i in colours:
            level.colour, level.own_colour = tuple(float(c) for c in colours[i]), True
            return


def placed(look: Look, meta: dict, scan: str = "") -> Look:
    """``look`` with every peak and level threshold that is placed on a tissue class or value
    (``at``) put there on the scan of ``meta``, then the transfer function's shift and stretch
    applied: a copy (the look itself is unchanged), what the material draws. LookError, naming the
    scan, when the scan lacks what the look asks for."""
    where = scan or meta.get("name", "the scan")
    scan_modality = meta.get("modality", "OTHER")
    if not fits(look.modality, scan_modality) and not modality_note(look, meta):
        raise LookError(
            f"{where}: the look is made for {look.modality} scans, this one is {scan_modality} "
            "(if that is wrong, set the modality when importing it)"
        )
    tf = look.transfer_function
    at = any(p.at for p in tf.peaks()) or any(lv.at for lv in look.levels[:-1]) or any(p.at for p in tf.extra_points)
    coloured = any(lv.labels and lv.label_colour for lv in look.levels)
    if not at and not coloured and tf.shift == 0.0 and tf.stretch == 1.0:
        return look
    # a copy of what placing changes (the transfer function, the levels' thresholds); the levels' style
    # tables are shared with ``look``, untouched (a whole deep copy costs more than the edit it serves)
    out = copy.copy(look)
    out.transfer_function = copy.deepcopy(look.transfer_function)
    out.levels = [copy.copy(lv) for lv in look.levels]
    try:
        for name, peak in zip(PEAKS, out.transfer_function.peaks()):
            if peak.at:
                peak.center = tissue_classes.place(peak.at, meta, centre=True)
        if any(p.at for p in tf.extra_points):
            out.transfer_function.extra_points = placed_points(
                tf.extra_points, lambda spec: tissue_classes.place(spec, meta, centre=True, clip=False)
            )
        for lv in out.levels[:-1]:
            if lv.at and not lv.labels:
                lv.min_density = tissue_classes.place(lv.at, meta, centre=False)
            if lv.labels and lv.label_colour:
                _segmentation_colour(lv, meta)
        shift_and_stretch(out.transfer_function, out.levels)  # after placing: it moves the placed values
        return out.validate() if at else out  # shift and stretch keep every value in its range
    except (tissue_classes.PlacementError, LookError) as exc:
        raise LookError(f"{where}: the look does not fit this scan: {exc}") from None
