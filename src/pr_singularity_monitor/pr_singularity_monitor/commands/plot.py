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
PNG figures of recorded trajectories: indices along each one (Figs.

6/7, 13/14), the family overview, the normalised rate of change (eq. 23, Figs. 10/17) for VT and
ACT bags.
"""

from __future__ import annotations

import argparse
import pathlib

from .analyze import limits_from
from .common import add_geometry_argument, add_limits_arguments, load_robot
from ..analysis.analyze import analyze
from ..analysis.recording import load_recording
from ..sim.bags import is_synthetic


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bags', nargs='+', help='bag folders')
    parser.add_argument('--out', required=True, help='output folder for the PNG files')
    add_limits_arguments(parser)
    add_geometry_argument(parser)


def family(name: str) -> str:
    return ''.join(c for c in name if c.isalpha()).upper() or 'OTHER'


def make_figures(bags: list[str], out: pathlib.Path, robot, limits) -> list[pathlib.Path]:
    """Write the figures for the bags into out; return their paths."""
    from ..analysis.plots import family_figure, rate_figure, trajectory_figure

    out.mkdir(parents=True, exist_ok=True)
    analyses = [analyze(load_recording(b), robot, limits) for b in bags]
    written = []
    groups: dict[str, list] = {}
    for bag, a in zip(bags, analyses):
        note = '(SYNTHETIC)' if is_synthetic(pathlib.Path(bag)) else ''
        written.append(trajectory_figure(a, limits, out / f'{a.recording.name}_indices.png', note))
        groups.setdefault(family(a.recording.name), []).append(a)
        if family(a.recording.name) in ('VT', 'ACT'):
            written.append(rate_figure(a, out / f'{a.recording.name}_rate.png'))
    for fam, members in groups.items():
        note = ' (SYNTHETIC)' if all(is_synthetic(pathlib.Path(b)) for b in bags) else ''
        written.append(family_figure(members, limits, f'{fam} trajectories, measured{note}',
                                     out / f'{fam}_family.png'))
    return written


def run(args: argparse.Namespace) -> int:
    written = make_figures(args.bags, pathlib.Path(args.out), load_robot(args), limits_from(args))
    for path in written:
        print(path)
    return 0
