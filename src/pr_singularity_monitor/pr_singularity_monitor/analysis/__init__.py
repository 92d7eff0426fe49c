# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""Offline analysis of recordings: smoothing, indices over a recording, calibration, reports."""
