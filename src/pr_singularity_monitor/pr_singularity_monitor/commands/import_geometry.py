# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Write our geometry YAML from the builders' config_params.yaml (one robot, one config).

Their 11-vector (R1 R2 R3 ds beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC, m and rad) becomes
the base and platform of our file, their q_lim the actuator strokes. The result is usable by
`--geometry` of every tool and by the monitor's `geometry_file`. An unknown robot or config is
exit code 2 with one line listing what the file holds.
"""

from __future__ import annotations

import argparse
import pathlib

from .common import CliError
from ..importers import pr4dof_config


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's options."""
    parser.add_argument('file', type=pathlib.Path, metavar='FILE',
                        help='their config_params.yaml (pr_bringup/config)')
    parser.add_argument('--robot', required=True, metavar='NAME',
                        help='robot entry, e.g. robot_3ups_rpu or robot_5p')
    parser.add_argument('--config', required=True, type=int, metavar='N',
                        help='configuration number of that robot (their general.yaml config)')
    parser.add_argument('--out', required=True, type=pathlib.Path, metavar='OUT.yaml',
                        help='geometry file to write')


def run(args: argparse.Namespace) -> int:
    """Write the geometry file; exit code 2 for an unknown robot or config."""
    geometry = pr4dof_config.import_geometry(args.file, args.robot, args.config)
    text = pr4dof_config.geometry_yaml(
        geometry, f'{args.file.name}, {args.robot} config {args.config}')
    try:
        args.out.write_text(text)
    except OSError as err:
        raise CliError(f'cannot write {args.out}: {err.strerror}') from err
    print(f'wrote {args.out}: {args.robot} config {args.config} '
          f'(ds {geometry.ds:g} m, strokes {list(geometry.q_min)}..{list(geometry.q_max)} m)')
    return 0
