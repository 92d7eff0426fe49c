# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The operator's dashboard: pure state, the token, the HTTP server and the page.

No ROS here; the node in nodes/dashboard.py feeds it.
"""
