# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading scans: header checks, readers, DICOM, label maps, import settings, scan metadata, tissue classes, samples."""

__all__ = [
    "dicom",
    "headers",
    "import_settings",
    "label_maps",
    "pixel_data",
    "readers",
    "samples",
    "scan_files",
    "scan_info",
    "tissue_classes",
]
