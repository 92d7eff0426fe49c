# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""`python -m pr_singularity_monitor <command>`: the command-line tools."""

import sys

from .cli import main

sys.exit(main())
