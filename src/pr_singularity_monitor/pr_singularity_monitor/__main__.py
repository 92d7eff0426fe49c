"""`python -m pr_singularity_monitor <command>`: the command-line tools."""

import sys

from .cli import main

sys.exit(main())
