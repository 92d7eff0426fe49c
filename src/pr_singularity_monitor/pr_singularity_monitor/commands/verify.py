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
Verify calibrated limits on verification trajectories (paper sec. 4.3, Fig. 15, Table 6).

Rules: at least 30% of n_TT verification trajectories; each ends near a limit; no trajectory
whose minimum stayed at or above a limit lost control. Exit code 1 when verification fails.
"""

from __future__ import annotations

import argparse

from .common import add_geometry_argument, CliError, fmt, format_table, load_robot
from ..analysis.analyze import analyze
from ..analysis.calibration import read_limits_yaml, verify
from ..analysis.minima import trajectory_minima
from ..analysis.recording import load_recording
from ..monitoring.decision import Limits


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bags', nargs='+', help='verification-trajectory bag folders (VT)')
    parser.add_argument('--limits', required=True, help='limits YAML written by calibrate')
    parser.add_argument('--n-test', type=int, default=None,
                        help='number of test trajectories (default: from the limits file)')
    add_geometry_argument(parser)


def run(args: argparse.Namespace) -> int:
    try:
        lim = read_limits_yaml(args.limits)
    except ValueError as err:
        raise CliError(str(err)) from err
    n_test = args.n_test if args.n_test is not None else lim.n_test
    if n_test is None:
        raise CliError(f'{args.limits} does not say how many test trajectories it came from; '
                       'pass --n-test')
    robot = load_robot(args)
    try:
        limits = Limits(lim.det_jd_limit, lim.omega_limit_deg,
                        omega_limits_deg=lim.omega_limits_deg)
    except ValueError as err:
        raise CliError(f'{args.limits}: {err}') from err
    analyses = [analyze(load_recording(b), robot, limits) for b in args.bags]
    minima = [trajectory_minima(a) for a in analyses]
    result = verify(minima, lim.det_jd_limit, lim.omega_limit_deg, n_test)
    rows = []
    for a, m, v in zip(analyses, minima, result.verdicts):
        ref = a.summary['reference'] or {}
        rows.append([m.name, fmt(abs(ref.get('det_jd_min', float('nan'))), 4),
                     fmt(m.det_jd_min, 4),
                     fmt(ref.get('omega_min_overall_deg', float('nan')), 2),
                     fmt(m.omega_min_deg, 2),
                     'lost control' if v.lost_control else 'complete',
                     'yes' if v.end_near_limit else 'NO',
                     'pass' if v.det_rule_ok and v.omega_rule_ok else 'FAIL'])
    print(format_table(['trajectory', '|J_D|min theory', 'measured', 'Omega_min theory',
                        'measured', 'execution', 'end near limit', 'verdict'], rows))
    unjudged = f" (pair(s) {', '.join(limits.unjudged_pairs)} not judged)" \
        if limits.unjudged_pairs else ''
    print(f'limits |det_jd| {lim.det_jd_limit}, Omega {lim.omega_limit_deg} deg{unjudged}; '
          f'{len(minima)} verification trajectories for n_TT = {n_test} (need {result.required})')
    print(f"|det_jd| limit: {'holds' if result.det_limit_ok else 'FAILS'}; "
          f"Omega limit: {'holds' if result.omega_limit_ok else 'FAILS'}")
    for problem in result.problems:
        print(f'  - {problem}')
    print('verification PASSED' if result.passed else 'verification FAILED')
    return 0 if result.passed else 1
