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
Regenerate the shipped SYNTHETIC bags (TT1-TT9, VT1-VT3, ACT1-ACT3) and their manifest.

The simulator (sim.physical) is seeded; the same code writes the same bytes.
"""

from __future__ import annotations

import argparse
import pathlib

from .common import add_geometry_argument, CliError, format_table, load_robot
from ..sim.bags import make_bags
from ..sim.trajectories import BY_NAME


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--out', default='bags', help='output folder (default: bags)')
    parser.add_argument('--only', default='', help='comma-separated names (default: all, '
                        'and the manifest; with --only no manifest is written)')
    add_geometry_argument(parser)


def run(args: argparse.Namespace) -> int:
    names = [n.strip() for n in args.only.split(',') if n.strip()]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise CliError(f"unknown trajectory {', '.join(unknown)}; known: {', '.join(BY_NAME)}")
    manifest = make_bags(pathlib.Path(args.out), load_robot(args), names=names)
    rows = []
    for b in manifest['bags']:
        gt = b['ground_truth']
        rows.append([b['name'], str(b['reference']['samples']),
                     'complete' if gt['completed'] else f"stops at sample {gt['loss_sample']}",
                     gt['loss_cause'] or '-', str(sum(b['messages'].values()))])
    print(format_table(['bag', 'ref samples', 'execution (ground truth)', 'cause', 'messages'],
                       rows))
    print(f'wrote {len(rows)} bag(s) to {args.out} (SYNTHETIC, from the simulator)')
    return 0
