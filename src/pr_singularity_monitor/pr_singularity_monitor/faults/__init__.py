# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""Fault injection for replays (inject) and the fault cases measured through the monitor (cases)."""
