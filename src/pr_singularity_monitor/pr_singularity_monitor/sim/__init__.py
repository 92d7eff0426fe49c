# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""Synthetic trajectories and bags. Everything here is simulated, never a real recording."""
