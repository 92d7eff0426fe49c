# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Importers of recordings that are not MCAP into rosbag2 MCAP bags.

Motive takes and the builders' controller logs, into rosbag2 MCAP bags that the replay node
and `analyze` read. No ROS imports.
"""
