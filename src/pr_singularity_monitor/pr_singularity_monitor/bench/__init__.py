# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""The benchmark: our code against baselines measured in the same run (see docs/performance.md)."""
