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
Import the builders' controller logs into an MCAP bag.

The logs are one text file per signal, one row per period; the bag's topics:
/mocap/platform/pose, /joint_states, /reference/pose, /controller/ang_ots.

The controller's measured poses come from forward kinematics of its encoders, not from motion
capture (the bag's metadata says so). Row k is stamped start + k * period. See
docs/rehab-stack.md.
"""

from __future__ import annotations

import argparse
import datetime
import pathlib

from .common import CliError
from ..importers import pr4dof_logs
from ..importers.common import ImportInputError, Summary, write_whole


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--pose', required=True, type=pathlib.Path, metavar='FILE',
                        help='measured poses (med_cart_*: x z theta psi, m and rad)')
    parser.add_argument('--joints', required=True, type=pathlib.Path, metavar='FILE',
                        help='encoder actuator lengths (med_qind_*: q13 q23 q33 q42, m)')
    parser.add_argument('--reference', type=pathlib.Path, metavar='FILE',
                        help='reference poses (ref_cart_*) -> /reference/pose')
    parser.add_argument('--ots', type=pathlib.Path, metavar='FILE',
                        help="the controller's online six Omega (med_angOTS_*, deg, pairs 12 13 "
                        '14 23 24 34) -> /controller/ang_ots (pr_msgs/PROTS)')
    parser.add_argument('--period', type=float, default=0.01, help='row period (s, default 0.01)')
    parser.add_argument('--start-time', metavar='ISO',
                        help='time of row 0, e.g. 2024-03-01T10:15:00+01:00 (no zone: UTC); '
                        "default: the pose file's modification time minus its duration")
    parser.add_argument('--out', required=True, type=pathlib.Path, help='new bag folder')


def start_ns(text: str) -> int:
    try:
        when = datetime.datetime.fromisoformat(text)
    except ValueError:
        raise CliError(f'--start-time {text!r} is not an ISO 8601 time') from None
    if when.tzinfo is None:
        when = when.replace(tzinfo=datetime.timezone.utc)
    return int(when.timestamp()) * 1_000_000_000 + when.microsecond * 1000


def run(args: argparse.Namespace) -> int:
    if not args.period > 0:
        raise CliError('--period must be > 0')
    files = {name: path for name, path in (('pose', args.pose), ('joints', args.joints),
                                           ('reference', args.reference), ('ots', args.ots))
             if path is not None}
    for path in files.values():
        if not path.is_file():
            raise CliError(f'{path}: no such file')
    start = (start_ns(args.start_time) if args.start_time
             else pr4dof_logs.default_start_ns(args.pose, args.period))
    summary = Summary()
    custom = {'source': 'pr_4dof controller logs: ' + ', '.join(
                  f'{name} {path.name}' for name, path in files.items()),
              'pose_note': pr4dof_logs.POSE_NOTE,
              'period_s': str(args.period)}
    try:
        write_whole(args.out, pr4dof_logs.messages(files, start, args.period, summary), custom)
    except ImportInputError as err:
        raise CliError(str(err)) from err
    print(summary.text(args.out))
    return 0
