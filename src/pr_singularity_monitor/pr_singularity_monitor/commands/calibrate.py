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
Calibrate the stop limits from test trajectories (paper sec. 4.2, Fig. 15, Table 5).

Limit per index = mean of the minima reached in the test trajectories (up to the loss of
control for stopped ones), rounded to thousandths (|J_D|) and hundredths of a degree (Omega).
Writes the monitor's params YAML.
"""

from __future__ import annotations

import argparse

from .analyze import execution_text
from .common import add_geometry_argument, CliError, fmt, format_table, load_robot
from ..analysis.analyze import analyze
from ..analysis.calibration import calibrate, write_limits_yaml
from ..analysis.minima import trajectory_minima
from ..analysis.recording import load_recording
from ..kinematics import PAIR_LABELS
from ..monitoring.decision import Limits


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bags', nargs='+', help='test-trajectory bag folders (TT)')
    parser.add_argument('--out', required=True, help='limits YAML to write (monitor params file)')
    parser.add_argument('--not-judged', nargs='+', default=[], metavar='PAIR',
                        choices=list(PAIR_LABELS),
                        help='Omega pairs left out (e.g. 14, a pair a symmetric design keeps '
                        'aligned): minima over the other pairs; the file gets omega_limits_deg '
                        'with 0.0 for these')
    add_geometry_argument(parser)


def table5(rows: list[list[str]]) -> str:
    return format_table(['trajectory', '|J_D|min theory', 'measured', 'Omega_min theory',
                         'measured', 'pair', 'execution'], rows)


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    unjudged = sorted(set(args.not_judged))
    if len(unjudged) == len(PAIR_LABELS):
        raise CliError('--not-judged leaves no Omega pair to calibrate')
    limits = (Limits(omega_limits_deg=[0.0 if lab in unjudged else Limits().omega_limit_deg
                                       for lab in PAIR_LABELS]) if unjudged else Limits())
    analyses = [analyze(load_recording(b), robot, limits) for b in args.bags]
    minima = [trajectory_minima(a) for a in analyses]
    try:
        cal = calibrate(minima)
    except ValueError as err:
        raise CliError(str(err)) from err
    rows = []
    for a, m in zip(analyses, minima):
        ref = a.summary['reference'] or {}
        rows.append([m.name, fmt(ref.get('det_jd_min', float('nan')), 4), fmt(m.det_jd_min, 4),
                     fmt(ref.get('omega_min_overall_deg', float('nan')), 4),
                     fmt(m.omega_min_deg, 4), '{}{}'.format(*m.dominant_pair),
                     execution_text(a.recording.execution or {})])
    rows.append(['Average', '', fmt(cal.det_jd_mean, 4), '', fmt(cal.omega_mean_deg, 4), '', ''])
    print(table5(rows))
    write_limits_yaml(args.out, cal, unjudged)
    over = f" over pairs other than {', '.join(unjudged)}" if unjudged else ''
    print(f'limits: |det_jd| {cal.det_jd_limit:.3f}, Omega {cal.omega_limit_deg:.2f} deg{over} '
          f'(from {cal.n_test} test trajectories) -> {args.out}')
    return 0
