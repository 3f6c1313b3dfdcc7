# SPDX-License-Identifier: GPL-3.0-or-later
"""The real CT scans bundled with the add-on (with their licence/attribution files beside them).

Both files' headers state their real axes (``TransformMatrix = 1 0 0 0 1 0 0 0 -1``: index x to the
patient's left, y to posterior, z to inferior: the slices run from the top of the head down). As
published they carried an identity direction, which showed the heads upside down; the header line
was corrected here (see ``data/samples/README.md``), so they need no orientation override anywhere.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

DATA_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "samples")


@dataclass(frozen=True)
class Sample:
    key: str
    label: str
    relpath: str
    description: str
    modality: str = "CT"  # what the scan is (its file cannot say: scanner numbers, no DICOM tag)

    @property
    def path(self) -> str:
        return os.path.join(DATA_DIR, self.relpath)


SAMPLES = {
    s.key: s
    for s in (
        Sample(
            "CT_HEAD_SMALL",
            "CT head (small, 64x64x93)",
            "ct_head_small/headsq.mhd",
            "VTK 'headsq' CT head, quarter resolution, 3.2 x 3.2 x 1.5 mm (BSD-style licence)",
        ),
        Sample(
            "CT_HEAD",
            "CT head (256x256x113)",
            "ct_head/CThead.mha",
            "UNC/Stanford CThead cadaver CT, voxels 1:1:2 (courtesy of North Carolina Memorial Hospital)",
        ),
    )
}
DEFAULT_SAMPLE = "CT_HEAD_SMALL"

# The shipped look files (the repository's sample_configs/, beside the package) and the example batch plans there
SAMPLE_CONFIGS = os.path.join(
    os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "sample_configs"
)
PLAN_PREFIX = "batch_"


def shipped_looks() -> list[str]:
    """The look files in sample_configs/ (not its example batch plans, ``batch_*.toml``), sorted."""
    if not os.path.isdir(SAMPLE_CONFIGS):
        return []
    return sorted(
        os.path.join(SAMPLE_CONFIGS, n)
        for n in os.listdir(SAMPLE_CONFIGS)
        if n.endswith(".toml") and not n.startswith(PLAN_PREFIX)
    )
