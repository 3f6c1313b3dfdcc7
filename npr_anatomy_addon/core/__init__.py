# SPDX-License-Identifier: GPL-3.0-or-later
"""What every stage shares: errors reported to the user, safe file writing, output names, PNG text metadata."""

__all__ = ["errors", "files", "names", "png_metadata"]
