# SPDX-License-Identifier: GPL-3.0-or-later
"""The real CT scans bundled with the add-on (with their licence/attribution files beside them)."""

from __future__ import annotations

import os
from dataclasses import dataclass

DATA_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "samples")


@dataclass(frozen=True)
class Sample:
    key: str
    label: str
    relpath: str
    orientation: str     # these files carry identity direction metadata; their real axes are L, P, I
    description: str

    @property
    def path(self) -> str:
        return os.path.join(DATA_DIR, self.relpath)


SAMPLES = {
    s.key: s for s in (
        Sample("CT_HEAD_SMALL", "CT head (small, 64x64x93)", "ct_head_small/headsq.mhd", "LPI",
               "VTK 'headsq' CT head, quarter resolution, 3.2 x 3.2 x 1.5 mm (BSD-style licence)"),
        Sample("CT_HEAD", "CT head (256x256x113)", "ct_head/CThead.mha", "LPI",
               "UNC/Stanford CThead cadaver CT, voxels 1:1:2 (courtesy of North Carolina Memorial Hospital)"),
    )
}
DEFAULT_SAMPLE = "CT_HEAD_SMALL"
