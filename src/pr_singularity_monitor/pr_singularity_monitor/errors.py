# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""Errors shared across modules that must not depend on ROS."""


class ConfigError(ValueError):
    """A configuration (parameter, file) the nodes or tools refuse to run with."""
