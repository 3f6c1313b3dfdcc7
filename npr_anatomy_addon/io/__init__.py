# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading scans: headers, readers, DICOM, label maps, settings, metadata, tissue classes, value stats, samples."""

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
    "value_stats",
]
