# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Write our geometry YAML from the builders' config_params.yaml (one robot, one config).

Their 11-vector (R1 R2 R3 ds beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC, m and rad) becomes
the base and platform of our file; the actuator strokes are their q_lim unless --strokes says
otherwise (their q_lim are their software limits: references run on the real robot go past
them), and the file and the printed line say which. FILE may also be a params file holding
only robot_config_params: then --strokes is required. The result is usable by `--geometry` of
every tool and by the monitor's `geometry_file`. An unknown robot or config is exit code 2 with
one line listing what the file holds.
"""

from __future__ import annotations

import argparse
import pathlib

from .common import add_strokes_argument, CliError
from ..analysis.strokes import Strokes
from ..importers import pr4dof_config


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's options."""
    parser.add_argument('file', type=pathlib.Path, metavar='FILE',
                        help='their config_params.yaml (pr_bringup/config), or a params file '
                        'with robot_config_params')
    parser.add_argument('--robot', metavar='NAME',
                        help='robot entry, e.g. robot_3ups_rpu or robot_5p (needed for '
                        'config_params.yaml)')
    parser.add_argument('--config', type=int, metavar='N',
                        help='configuration number of that robot (their general.yaml config)')
    parser.add_argument('--out', required=True, type=pathlib.Path, metavar='OUT.yaml',
                        help='geometry file to write')
    add_strokes_argument(parser, "the robot's q_lim in FILE")


def run(args: argparse.Namespace) -> int:
    """Write the geometry file; exit code 2 for an unknown robot or config, or no strokes."""
    build = pr4dof_config.import_build(args.file, args.robot, args.config, args.strokes)
    g = build.geometry
    text = pr4dof_config.geometry_yaml(g, build.source, build.strokes_source)
    try:
        args.out.write_text(text)
    except OSError as err:
        raise CliError(f'cannot write {args.out}: {err.strerror}') from err
    print(f'wrote {args.out}: {build.source} (ds {g.ds:g} m)')
    print(Strokes(g.q_min, g.q_max, build.strokes_source).text()
          + ('' if args.strokes else '; their software limits, override with --strokes'))
    return 0
