# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""Sub-commands of the command-line tool, one module each (add_arguments + run)."""
