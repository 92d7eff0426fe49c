# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Fault injection for replays and the fault cases measured through the monitor.

The injection is in inject, the cases in cases.
"""
