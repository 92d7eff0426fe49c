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
Singularity indices (det_jd, the six Omega_ij, dominant pair, class) for given poses.

Poses come from --pose X Z THETA_DEG PSI_DEG (metres, degrees) or from a CSV file with the
columns x,z,theta_deg,psi_deg. Unreachable poses (outside the geometry's strokes and bounds)
are an error.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import numpy as np

from .common import (add_geometry_argument, CliError, fmt, format_table, index_records, load_robot,
                     read_csv_columns)
from ..kinematics import PAIR_LABELS, Robot

CSV_COLUMNS = ('x', 'z', 'theta_deg', 'psi_deg')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument('--pose', nargs=4, type=float, metavar=('X', 'Z', 'THETA_DEG', 'PSI_DEG'),
                     help='one pose: x_m (m), z_m (m), theta (deg), psi (deg)')
    src.add_argument('--csv', metavar='FILE', help='CSV with columns x,z,theta_deg,psi_deg')
    parser.add_argument('--json', action='store_true', help='print a JSON list instead of a table')
    add_geometry_argument(parser)


def read_pose_csv(path: str | pathlib.Path) -> np.ndarray:
    """Poses (N, 4) in m and rad from a CSV file; CliError naming the line for bad content."""
    arr = read_csv_columns(path, CSV_COLUMNS)
    arr[:, 2:] = np.radians(arr[:, 2:])
    return arr


def checked_poses(robot: Robot, poses: np.ndarray) -> np.ndarray:
    """Return the poses, or CliError for the first non-finite or unreachable one."""
    for k, broken in enumerate(robot.workspace_violations(poses)):
        if broken:
            raise CliError(f"pose {k} is unreachable: {'; '.join(broken)}")
    return poses


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    if args.pose is not None:
        if not all(math.isfinite(v) for v in args.pose):
            raise CliError('--pose values must be finite numbers')
        x, z, th, ps = args.pose
        poses = np.array([[x, z, math.radians(th), math.radians(ps)]])
    else:
        poses = read_pose_csv(args.csv)
    poses = checked_poses(robot, poses)
    ind = robot.indices(poses)
    records = index_records(ind, robot.classify(poses))
    if args.json:
        print(json.dumps(records, indent=2))
        return 0
    header = ['x_m', 'z_m', 'theta_deg', 'psi_deg', 'det_jd', 'det_jd_raw',
              *(f'O{lab}_deg' for lab in PAIR_LABELS), 'pair', 'gap', 'class']
    rows = []
    for k, rec in enumerate(records):
        rows.append([
            fmt(ind.pose[k, 0], 4), fmt(ind.pose[k, 1], 4),
            fmt(math.degrees(ind.pose[k, 2]), 2), fmt(math.degrees(ind.pose[k, 3]), 2),
            fmt(ind.det_jd[k], 5), fmt(ind.det_jd_raw[k], 5),
            *(fmt(v, 3) for v in ind.omega_deg[k]),
            '{}{}'.format(*rec['dominant_pair']), fmt(ind.linear_gap[k], 4), rec['class'],
        ])
    print(format_table(header, rows))
    return 0
