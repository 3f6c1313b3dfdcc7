# SPDX-License-Identifier: GPL-3.0-or-later
"""How good and how fast the brain mask is: ``python bench/bench_brain_mask.py [--repeat 2]
[--shared-data DIR] [--scan MR.nii.gz ...]``.

Overlap: the mask found (``volume.brain_mask.find_brain``) against a reference mask, as the Dice
coefficient 2|A and B| / (|A| + |B|), with the share of the mask inside the reference (what it holds that
the reference does not: scalp, skull, eyes) and the share of the reference it covers, on each reference of
the shared data that is there (resampled onto the MRI's grid in patient space, no registration):

- ``mri_head_philips/``: a whole-head 3T T1 MPRAGE and HD-BET's brain mask of that same head (the
  subject's own reference: the brain with the fluid around it, up to the inner table of the skull);
- ``mri_head_spm/``: SPM's single subject and its average of 152 heads, in MNI space, against that space's
  intracranial mask (``mask_ICV.nii``: a population's, not the subject's, so a lower bound).

Time: the mask's seconds against the import's own (``prepare_volume`` without the mask, no cache, the
.vdb written) on each ``--scan``, interleaved (import, mask, import, mask, ...) so that both see the same
load; the ratio of the medians is printed (the target: at most 0.5). Nothing is asserted (a benchmark).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from npr_anatomy_addon.io.headers import itk  # noqa: E402
from npr_anatomy_addon.io.import_settings import ImportSettings  # noqa: E402
from npr_anatomy_addon.io.readers import read_scan  # noqa: E402
from npr_anatomy_addon.volume.brain_mask import find_brain  # noqa: E402
from npr_anatomy_addon.volume.pipeline import prepare_volume  # noqa: E402

SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")
# (folder, reference mask, the whole-head T1s it is the reference of, what it is)
REFERENCES = (
    ("mri_head_philips", "brain_mask_hdbet.nii.gz", ("T1.nii.gz",), "HD-BET's mask of the same head"),
    ("mri_head_spm", "mask_ICV.nii", ("single_subj_T1.nii", "avg152T1.nii"), "MNI space's intracranial mask"),
)


def dice(a: np.ndarray, b: np.ndarray) -> float:
    return 2.0 * float(np.count_nonzero(a & b)) / max(1, int(np.count_nonzero(a)) + int(np.count_nonzero(b)))


def reference_on(image, reference) -> np.ndarray:
    """The reference mask on ``image``'s grid (patient space, linear interpolation, half and above)."""
    sitk = itk()
    moved = sitk.Resample(sitk.Cast(reference, sitk.sitkFloat32), image, sitk.Transform(), sitk.sitkLinear, 0.0)
    return sitk.GetArrayFromImage(moved) >= 0.5


def overlaps(shared: str) -> None:
    sitk = itk()
    for folder, mask_name, scans, what in REFERENCES:
        path = os.path.join(shared, folder, mask_name)
        if not os.path.isfile(path):
            print(f"overlap: {path} not found (the shared data's {folder}/); skipped")
            continue
        reference = sitk.ReadImage(path)
        for name in scans:
            image = sitk.ReadImage(os.path.join(shared, folder, name))
            found = find_brain(image)
            if not found.found:
                print(f"{folder}/{name}: no brain found: {found.problem}")
                continue
            ref = reference_on(image, reference)
            both = int(np.count_nonzero(found.mask & ref))
            voxel_ml = float(np.prod(image.GetSpacing())) / 1000.0
            print(
                f"{folder}/{name}: Dice {dice(found.mask, ref):.3f} against {mask_name} ({what}); "
                f"{100 * both / max(1, int(found.mask.sum())):.1f}% of the mask inside it, "
                f"{100 * both / max(1, int(ref.sum())):.1f}% of it covered (mask {found.volume_ml:.0f} mL, "
                f"reference {ref.sum() * voxel_ml:.0f} mL)",
                flush=True,
            )


def timings(scans: list, repeat: int) -> None:
    cache = tempfile.mkdtemp(prefix="brain-bench-")
    for scan in scans:
        if not os.path.exists(scan):
            print(f"time: {scan} not found; skipped")
            continue
        imports, masks = [], []
        for _ in range(repeat):
            t = time.perf_counter()
            prepare_volume(scan, ImportSettings(), cache, use_cache=False)
            imports.append(time.perf_counter() - t)
            image = read_scan(scan).image
            t = time.perf_counter()
            find_brain(image)
            masks.append(time.perf_counter() - t)
        imp, mask = statistics.median(imports), statistics.median(masks)
        print(
            f"{os.path.basename(scan)}: import {imp:.2f} s, brain mask {mask:.2f} s: {mask / imp:.2f} of the "
            f"import's time (target <= 0.5; medians of {repeat}, interleaved)",
            flush=True,
        )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--shared-data", default=SHARED)
    ap.add_argument("--scan", nargs="*", default=None, help="scans to time (default: the shared whole-head MRIs)")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--no-overlap", action="store_true")
    args = ap.parse_args(argv)
    if not args.no_overlap:
        overlaps(args.shared_data)
    scans = (
        args.scan
        if args.scan is not None
        else [
            os.path.join(args.shared_data, "mri_head", "MR.nii.gz"),
            os.path.join(args.shared_data, "mri_head_chris", "chris_t1.nii.gz"),
            os.path.join(args.shared_data, "mri_head_philips", "T1.nii.gz"),
        ]
    )
    timings(scans, max(1, args.repeat))
    return 0


if __name__ == "__main__":
    sys.exit(main())
