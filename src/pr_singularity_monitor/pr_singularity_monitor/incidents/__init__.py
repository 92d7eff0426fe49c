# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The incident recorder's pure parts. No ROS imports (the node is nodes/incident_recorder.py).

The parts: the ring buffer, the window around a stop, the bag and its name, the disk bound.
"""
