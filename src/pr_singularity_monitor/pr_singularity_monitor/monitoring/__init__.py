# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Per-sample monitoring logic, pure (no ROS).

Input conversion, stamps, judgement, latch, assembly-mode tracking and the plain-float
pipeline that the monitor node runs per sample.
"""
