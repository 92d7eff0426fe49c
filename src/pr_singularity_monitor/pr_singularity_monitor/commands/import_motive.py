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
Import an OptiTrack Motive CSV take (one rigid body) into an MCAP bag of PoseStamped.

The poses go on /mocap/platform/pose, in the robot base frame (Z up); optionally the
controller's actuator log too.

Stamps: the take's Capture Start Time (taken as UTC) + each frame's Time (Seconds). Untracked
frames (empty cells) give no message: the monitor sees the gap. See docs/rehab-stack.md.
"""

from __future__ import annotations

import argparse
import heapq
import pathlib

from .common import CliError
from ..importers import motive, pr4dof_logs
from ..importers.common import ImportInputError, Summary, write_whole


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('take', type=pathlib.Path, help='Motive CSV export (TAKE.csv)')
    parser.add_argument('--rigid-body', required=True, metavar='NAME',
                        help="the platform's rigid body, by its Motive name")
    parser.add_argument('--out', required=True, type=pathlib.Path, help='new bag folder')
    parser.add_argument('--joints', type=pathlib.Path, metavar='FILE',
                        help="the controller's actuator-length log (4 columns, q13 q23 q33 "
                        "q42 in m, one row per --period from the take's start) -> /joint_states")
    parser.add_argument('--period', type=float, default=0.01,
                        help='--joints row period (s, default 0.01)')
    parser.add_argument('--joints-offset', type=float, default=0.0, metavar='S',
                        help='--joints first row at take start + S seconds (default 0: the '
                        "builders' recorder starts Motive's recording with the controller)")
    parser.add_argument('--mocap-to-base', type=float, nargs=7,
                        metavar=('X', 'Y', 'Z', 'QX', 'QY', 'QZ', 'QW'),
                        default=list(motive.Y_UP_TO_Z_UP),
                        help='Motive frame in the robot base frame (default: Y-up to Z-up, '
                        '(x, y, z) = (X, -Z, Y))')


def run(args: argparse.Namespace) -> int:
    if not args.period > 0:
        raise CliError('--period must be > 0')
    if not args.take.is_file():
        raise CliError(f'{args.take}: no such file')
    summary = Summary()
    try:
        take, poses = motive.frames(args.take, args.rigid_body, args.mocap_to_base, summary)
        streams = [poses]
        if args.joints is not None:
            start = take.start_ns + int(round(args.joints_offset * 1e9))
            streams.append(pr4dof_logs.messages({'joints': args.joints}, start, args.period,
                                                summary))
        custom = {'source': f"OptiTrack Motive take {take.meta.get('Take Name', args.take.name)}"
                            f" (Format Version {take.meta.get('Format Version')}), rigid body "
                            f'{args.rigid_body}',
                  'capture_start_time': take.meta['Capture Start Time'] + ' (taken as UTC)',
                  'frame': 'robot base, Z up (REP 103)'}
        write_whole(args.out, heapq.merge(*streams, key=lambda m: m[0]), custom)
    except ImportInputError as err:
        raise CliError(str(err)) from err
    print(summary.text(args.out))
    return 0
