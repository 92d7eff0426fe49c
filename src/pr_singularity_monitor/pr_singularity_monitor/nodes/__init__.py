# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""ROS 2 plumbing: the monitor and replay nodes. Only this package imports rclpy."""
