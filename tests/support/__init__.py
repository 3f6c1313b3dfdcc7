# SPDX-License-Identifier: GPL-3.0-or-later
"""Helpers the tests share: paths and real scans, generated bad input, a phantom, a panel layout checker."""

__all__ = ["bad_corpus", "batch_kill", "layout_check", "look_files", "paths", "phantom", "scene", "stage"]
