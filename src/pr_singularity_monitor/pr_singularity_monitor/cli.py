# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
One command-line entry with sub-commands; each sub-command lives in commands/<name>.py.

`python -m pr_singularity_monitor <command> ...` and the console script that `ros2 run
pr_singularity_monitor singularity_tools <command> ...` finds both end here.
"""

from __future__ import annotations

import argparse
import sys
import typing

from .bagio import BagError
from .commands import (
    analyze,
    bench,
    calibrate,
    check_trajectory,
    demo,
    design_check,
    fit_plant,
    fk,
    import_geometry,
    import_motive,
    import_pr4dof,
    indices,
    make_bags,
    plot,
    report,
    simulate,
    verify,
)
from .commands.common import CliError
from .errors import ConfigError
from .kinematics import GeometryError

PROG = 'pr_singularity_monitor'

COMMANDS: dict[str, typing.Any] = {
    'indices': indices,
    'demo': demo,
    'make-bags': make_bags,
    'analyze': analyze,
    'calibrate': calibrate,
    'verify': verify,
    'check-trajectory': check_trajectory,
    'plot': plot,
    'report': report,
    'fk': fk,
    'bench': bench,
    'import-motive': import_motive,
    'import-pr4dof': import_pr4dof,
    'import-geometry': import_geometry,
    'design-check': design_check,
    'simulate': simulate,
    'fit-plant': fit_plant,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.strip().splitlines()[0])
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for name, module in COMMANDS.items():
        doc = (module.__doc__ or '').strip()
        cmd = sub.add_parser(name, help=doc.splitlines()[0] if doc else None, description=doc)
        module.add_arguments(cmd)
        cmd.set_defaults(run=module.run)
    return parser


def main(argv: typing.Sequence[str] | None = None) -> int:
    """Run one sub-command; a bad input is one line on stderr and exit code 2, not a traceback."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (CliError, GeometryError, BagError, ConfigError) as err:
        print(f'{PROG} {args.command}: error: {err}', file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


def main_entry() -> int:
    """Run the `singularity_tools <command>` console script (sys.argv holds the command)."""
    return main(sys.argv[1:])
