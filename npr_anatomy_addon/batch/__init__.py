# SPDX-License-Identifier: GPL-3.0-or-later
"""Batches: plans expanded to jobs, run on warm local workers or a Dask cluster."""

__all__ = ["plan", "runner", "session", "worker"]
